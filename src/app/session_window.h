// The session's window (GLFW + ImGui): the participant form, the instructions, and each trial by
// the protocol's response method (rating keys, a slider, a paired comparison side by side or in
// sequence, a live-shader match), with the stimulus drawn in a region of its own (the panels
// beside and below it, never over it), at the [display] profile's visual angle or 1:1, images
// preloaded, and each trial's onset taken from the buffer swap that first showed it.
#pragma once

#include <map>
#include <string>

#include "app/cli.h"
#include "experiment/session_files.h"
#include "experiment/store.h"

namespace lucent::cli {

// The per-session CSV and event log, in --data-dir or beside the database (DB-sessions/).
Result<std::unique_ptr<experiment::SessionFiles>> open_session_files(const Args& args, const experiment::Protocol& p,
                                                                     const experiment::SessionRecord& rec,
                                                                     const std::string& db);

int run_session_window(const Args& args, const experiment::Protocol& protocol, experiment::Store& store,
                       const std::string& participant, const experiment::SessionOptions& options,
                       bool form_given, const std::string& db_path);

}  // namespace lucent::cli
