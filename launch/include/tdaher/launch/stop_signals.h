// One way every tdaher command stops on SIGINT (Ctrl-C) and SIGTERM (a supervisor, `kill`): the
// signal sets a process-wide flag instead of killing the process, and the command's loop sees it
// and ends cleanly (its DDS entities, and Fast DDS's /dev/shm files, removed; checkpoints written).
#pragma once

#include <atomic>

namespace tdaher::launch {

// Installs the handlers (idempotent).
void stop_on_signals();
// Set once SIGINT or SIGTERM arrived (after stop_on_signals).
const std::atomic<bool>& stop_requested();

}  // namespace tdaher::launch
