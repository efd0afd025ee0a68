// The Results workspace: the calls `lucent tables` makes (the Markdown tables and the plots of
// the sessions' database), with the tables and the first box plot shown.
#include "app/workspaces/workspace.h"

#include <GLFW/glfw3.h>

#include "analysis/report.h"
#include "analysis/tables.h"

namespace lucent::cli::app {

namespace {

class ResultsWorkspace final : public Workspace {
 public:
  explicit ResultsWorkspace(Shared& s) : s_(s) {}
  const char* name() const override { return "Results"; }

  bool key(int key) override {
    if (key != GLFW_KEY_R) return false;
    start_tables();
    return true;
  }

  void draw_panel(const Frame&) override {
    ImGui::InputText("database", s_.db_path, sizeof s_.db_path);
    if (ImGui::Button("Tables 1-4 (R)")) start_tables();
    std::filesystem::path plot;
    {
      std::lock_guard<std::mutex> lock(s_.job.m);
      ImGui::TextUnformatted(text_.empty() ? "(no tables yet)" : text_.c_str());
      plot = plot_;
    }
    if (!plot.empty()) plot_pic_.show(plot, 600);
  }

 private:
  void start_tables() {
    s_.job.start("tables", [this, db = std::string(s_.db_path)]() -> Status {
      Result<analysis::Analysis> a = analysis::analyze(db);
      if (!a) return a.error();
      Result<std::vector<std::filesystem::path>> files = analysis::write_report(*a, {"md", "plots"}, s_.out / "tables", db);
      if (!files) return files.error();
      std::filesystem::path plot;  // the first box plot, to show
      for (const std::filesystem::path& f : *files)
        if (f.extension() == ".png" && f.filename().string().rfind("boxplot_", 0) == 0 && (plot.empty() || f < plot)) plot = f;
      std::lock_guard<std::mutex> lock(s_.job.m);
      text_ = analysis::tables_markdown(*a);
      plot_ = plot;
      return {};
    });
  }

  Shared& s_;
  std::string text_;  // written by the job under the job's mutex, with plot_
  std::filesystem::path plot_;
  Picture plot_pic_;
};

}  // namespace

std::unique_ptr<Workspace> make_results_workspace(Shared& s) { return std::make_unique<ResultsWorkspace>(s); }

}  // namespace lucent::cli::app
