configure_file(core/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/core/version.h @ONLY)

# Layer targets. Each links only what it needs; third-party types stay in .cpp files.
add_library(lucent_core STATIC
  core/atomic_file.cpp core/default_scene.cpp core/memory.cpp core/mesh.cpp core/parallel.cpp core/platform.cpp core/repair.cpp core/resources.cpp core/sha256.cpp core/topology.cpp)
target_include_directories(lucent_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(lucent_core PUBLIC glm::glm Threads::Threads PRIVATE OpenSSL::Crypto lucent_warnings lucent_sanitizers)
target_link_libraries(lucent_core INTERFACE lucent_sanitizers)

add_library(lucent_io STATIC
  io/assimp_import.cpp io/gltf_import.cpp io/image_io.cpp io/mesh_import.cpp io/mesh_report.cpp io/obj_import.cpp
  io/mesh_write.cpp io/tinygltf_impl.cpp io/toml_fields.cpp)
target_link_libraries(lucent_io PUBLIC lucent_core PkgConfig::TOMLPP
  PRIVATE assimp::assimp nlohmann_json::nlohmann_json PkgConfig::OIIO ${STB_LIBRARY}
  lucent_warnings lucent_sanitizers)
target_include_directories(lucent_io PRIVATE ${TINYGLTF_INCLUDE_DIR} ${STB_INCLUDE_DIR})
# Third-party implementation: not held to Lucent's warning flags.
set_source_files_properties(io/tinygltf_impl.cpp PROPERTIES COMPILE_OPTIONS "-w")
target_link_libraries(lucent_io INTERFACE lucent_sanitizers)

add_library(lucent_render STATIC
  render/camera.cpp render/effect_choice.cpp render/egl_context.cpp render/environment.cpp render/gl_util.cpp
  render/glfw_context.cpp render/lambert_renderer.cpp render/medium.cpp render/shading.cpp render/shading_glsl.cpp
  render/stimulus_file.cpp render/stimulus_renderer.cpp)
target_link_libraries(lucent_render PUBLIC lucent_core lucent_io lucent_raytrace lucent_bake
  PRIVATE OpenGL::OpenGL OpenGL::EGL glfw lucent_warnings lucent_sanitizers)
target_link_libraries(lucent_render INTERFACE lucent_sanitizers)

add_library(lucent_raytrace STATIC raytrace/ray_scene.cpp raytrace/thickness.cpp)
target_link_libraries(lucent_raytrace PUBLIC lucent_core embree PRIVATE lucent_warnings lucent_sanitizers)
target_link_libraries(lucent_raytrace INTERFACE lucent_sanitizers)

add_library(lucent_bake STATIC bake/ao_integrator.cpp bake/atlas.cpp bake/baker.cpp bake/texels.cpp)
target_link_libraries(lucent_bake PUBLIC lucent_core lucent_raytrace PRIVATE lucent_io embree Threads::Threads nlohmann_json::nlohmann_json
  lucent_warnings lucent_sanitizers)
target_include_directories(lucent_bake PRIVATE ${TINYGLTF_INCLUDE_DIR} ${STB_INCLUDE_DIR})
# The AO sample loop takes square roots of numbers it knows are not negative: without errno the
# compiler can vectorise it.
set_source_files_properties(bake/ao_integrator.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno")
target_link_libraries(lucent_bake INTERFACE lucent_sanitizers)

add_library(lucent_textures STATIC textures/eq2.cpp textures/metrics.cpp textures/selection.cpp
  textures/selection_render.cpp textures/package.cpp textures/override.cpp)
target_link_libraries(lucent_textures PUBLIC lucent_core lucent_bake
  PRIVATE lucent_render lucent_io embree PkgConfig::FFTW3F Threads::Threads nlohmann_json::nlohmann_json lucent_warnings
  lucent_sanitizers)
target_link_libraries(lucent_textures INTERFACE lucent_sanitizers)

add_library(lucent_pathtrace STATIC pathtrace/compare.cpp pathtrace/effects.cpp pathtrace/fit.cpp pathtrace/path_tracer.cpp
  pathtrace/shading_bake.cpp pathtrace/stimulus_reference.cpp)
target_link_libraries(lucent_pathtrace PUBLIC lucent_core lucent_render
  PRIVATE lucent_bake lucent_textures embree PkgConfig::NLOPT Threads::Threads lucent_warnings lucent_sanitizers)
target_link_libraries(lucent_pathtrace INTERFACE lucent_sanitizers)

add_library(lucent_print STATIC print/calibration.cpp print/package.cpp print/preflight.cpp print/thicken.cpp print/threemf.cpp)
target_link_libraries(lucent_print PUBLIC lucent_core lucent_bake
  PRIVATE lucent_io embree ${LIB3MF_LIBRARY} nlohmann_json::nlohmann_json lucent_warnings lucent_sanitizers)
target_include_directories(lucent_print PRIVATE ${LIB3MF_INCLUDE_DIR})
# lib3mf 1.8's headers do not pass Lucent's warning flags: only its own file sees them.
set_source_files_properties(print/threemf.cpp PROPERTIES COMPILE_OPTIONS "-Wno-pedantic;-Wno-shadow;-Wno-unused-parameter")
target_link_libraries(lucent_print INTERFACE lucent_sanitizers)

add_library(lucent_experiment STATIC
  experiment/protocol.cpp experiment/responses_csv.cpp experiment/schedule.cpp experiment/session.cpp
  experiment/session_files.cpp experiment/store.cpp)
target_link_libraries(lucent_experiment PUBLIC lucent_core
  PRIVATE lucent_io PkgConfig::TOMLPP SQLite::SQLite3 lucent_warnings lucent_sanitizers)
target_link_libraries(lucent_experiment INTERFACE lucent_sanitizers)

add_library(lucent_analysis STATIC analysis/design.cpp analysis/plots.cpp analysis/report.cpp analysis/stats.cpp analysis/tables.cpp)
target_link_libraries(lucent_analysis PUBLIC lucent_core lucent_experiment
  PRIVATE PkgConfig::PLPLOT nlohmann_json::nlohmann_json lucent_warnings lucent_sanitizers)
target_link_libraries(lucent_analysis INTERFACE lucent_sanitizers)

add_library(lucent_study STATIC study/stages.cpp study/stimulus_set.cpp)
target_link_libraries(lucent_study PUBLIC lucent_core lucent_bake lucent_print lucent_render lucent_textures
  PRIVATE lucent_io lucent_raytrace PkgConfig::TOMLPP nlohmann_json::nlohmann_json Threads::Threads
  lucent_warnings lucent_sanitizers)
target_link_libraries(lucent_study INTERFACE lucent_sanitizers)

add_executable(lucent
  app/main.cpp app/cli.cpp app/cmd_demo.cpp app/cmd_info.cpp app/cmd_render.cpp app/cmd_view.cpp
  app/cmd_bake.cpp app/cmd_bench.cpp app/cmd_session.cpp app/cmd_tables.cpp app/cmd_textures.cpp app/cmd_export.cpp app/cmd_stimuli.cpp app/cmd_app.cpp app/workspaces/workspace.cpp app/workspaces/stimulus.cpp app/workspaces/bake.cpp app/workspaces/export.cpp app/workspaces/sessions.cpp app/workspaces/results.cpp app/key_queue.cpp app/session_window.cpp app/cmd_reference.cpp app/cmd_bench_translucency.cpp app/cmd_fit.cpp app/cmd_repair.cpp app/cmd_bench_vertex.cpp app/cmd_compare.cpp)
target_link_libraries(lucent PRIVATE lucent_io lucent_render lucent_pathtrace lucent_study lucent_experiment lucent_analysis lucent_bake lucent_textures lucent_print nlohmann_json::nlohmann_json PkgConfig::IMGUI glfw
  OpenGL::OpenGL ${CMAKE_DL_LIBS}
  lucent_warnings lucent_sanitizers)
install(TARGETS lucent RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
