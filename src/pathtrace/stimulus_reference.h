// A stimulus file's scene as the path tracer sees it: the same mesh, texture, camera and booth
// as `lucent render`, the medium of its [medium] section (or a given one), the environment
// importance-sampled at the shader's scale (mean luminance 1, times L_i).
#pragma once

#include <memory>
#include <string>

#include "pathtrace/path_tracer.h"
#include "render/stimulus_file.h"

namespace lucent::pathtrace {

struct StimulusReference {
  ReferenceScene scene;
  ReferenceOptions options;
  std::shared_ptr<const textures::EnvironmentSampler> environment;  // owned here (diffused)
  std::string source;  // the stimulus's name, for messages
};

// The scene of a loaded stimulus. Without a [medium] section, `fallback` fills the object.
Result<StimulusReference> make_stimulus_reference(const LoadedStimulus& stim, const Medium& fallback = Medium{});

// The booth of a stimulus as the reference's light: directional presets become a lamp of the
// stimulus's angular radius and irradiance pi L_i; diffused the environment (procedural or the
// stimulus's map) at the shader's scale times L_i.
Result<Light> booth_light(const LoadedStimulus& stim, const Camera& camera,
                          std::shared_ptr<const textures::EnvironmentSampler>& environment);

}  // namespace lucent::pathtrace
