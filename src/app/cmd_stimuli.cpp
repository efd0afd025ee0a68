// `lucent stimuli build|status SET.toml`: a study's stimuli in one command.
#include <cstdio>
#include <iostream>
#include <thread>

#include "app/cli.h"
#include "core/resources.h"
#include "app/progress.h"
#include "study/stimulus_set.h"

namespace lucent::cli {

int run_stimuli(const Args& args) {
  if (args.positional.size() != 2 || (args.positional[0] != "build" && args.positional[0] != "status")) {
    std::cerr << "lucent stimuli: expected 'build SET.toml' or 'status SET.toml'\n";
    return kBadUsage;
  }
  std::optional<std::filesystem::path> root;
  if (auto r = args.value("mesh-root")) root = *r;
  std::optional<std::filesystem::path> env_root;
  if (auto r = args.value("env-root")) env_root = *r;
  // A set shipped with an installed Lucent is found from any folder; it then builds here (its own
  // folder is the system's), in stimuli/build/<set>.
  const std::filesystem::path set_file = find_resource(args.positional[1]);
  Result<study::SetSpec> set = study::load_set(set_file, root, env_root);
  if (!set) return report(set.error());
  const bool installed = set_file != std::filesystem::path(args.positional[1]);
  const std::filesystem::path dir = args.value("out")      ? std::filesystem::path(*args.value("out"))
                                    : installed            ? std::filesystem::path("stimuli") / "build" / set->name
                                                           : study::default_build_dir(*set);
  if (args.positional[0] == "status") {
    size_t stale = 0;
    std::printf("stimulus set %s (%zu geometries) in %s\n", set->name.c_str(), set->geometries.size(), dir.c_str());
    for (const study::GeometryStatus& g : study::set_status(*set, dir)) {
      if (!g.error.empty()) {
        std::printf("  %-12s cannot be read: %s\n", g.name.c_str(), g.error.c_str());
        ++stale;
        continue;
      }
      for (const study::StageStatus& st : g.stages) {
        std::printf("  %-12s %-8s %s%s\n", g.name.c_str(), st.stage.c_str(), st.up_to_date ? "up to date" : "stale: ",
                    st.up_to_date ? "" : st.why.c_str());
        stale += !st.up_to_date;
      }
    }
    std::printf("%zu stage(s) to build\n", stale);
    return kOk;
  }
  std::printf("lucent stimuli build: %s, %zu geometries -> %s\n", set->name.c_str(), set->geometries.size(), dir.c_str());
  ProgressBar bar;
  const study::BuildSummary s = study::build_set(*set, dir, console_build_control<study::BuildControl>(bar));
  if (s.built == 0 && s.failures.empty()) std::printf("nothing to do: every stage is up to date\n");
  std::printf("%zu stage(s) built, %zu up to date, %zu failed in %.1f s (CPU utilisation %.0f %% of %u cores); "
              "manifest.json, overview.png, index.html\n",
              s.built, s.cached, s.failures.size(), s.seconds, 100 * s.cpu_utilisation,
              std::max(1u, std::thread::hardware_concurrency()));
  for (const std::string& f : s.failures) std::printf("  failed: %s\n", f.c_str());
  return s.exit_code;
}

}  // namespace lucent::cli
