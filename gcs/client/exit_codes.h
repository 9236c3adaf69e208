// Exit codes of every `kestrel` command: one table, shown in `kestrel --help`, that scripts rely
// on.
#pragma once

namespace kestrel::gcs {

enum ExitCode : int {
  kExitOk = 0,        // the operation succeeded
  kExitFailure = 1,   // the operation failed (command failed, demo step failed, DDS error ...)
  kExitUsage = 2,     // bad command line (unknown option, invalid value or vehicle name)
  kExitTimeout = 3,   // timed out, or no vehicle seen / listening
  kExitRejected = 4,  // the vehicle rejected the command
  kExitChildFailed =
      5,  // a program started by `kestrel sim` / `kestrel demo` could not start or died
  kExitInterrupted = 130,  // stopped by Ctrl-C / SIGTERM before the operation finished
};

// The table as text for --help.
inline constexpr const char* kExitCodeHelp =
    "Exit codes:\n"
    "  0    ok\n"
    "  1    the operation failed (command failed, demo step failed, DDS error)\n"
    "  2    usage error (unknown option, invalid value or vehicle name)\n"
    "  3    timeout, or no vehicle seen / listening\n"
    "  4    the vehicle rejected the command\n"
    "  5    a child program (kestrel-sim, kestreld) could not start or died\n"
    "  130  interrupted (Ctrl-C / SIGTERM)\n";

}  // namespace kestrel::gcs
