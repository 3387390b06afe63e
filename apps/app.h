// The moeps command line as a library entry point: main.cc calls Run; the command-line fuzz target calls
// ParseOnly.
#pragma once

#include <string>
#include <vector>

namespace moeps::app {

// Runs `moeps` with the process arguments (argv[0] is the program name). Returns the process exit code:
//   0 success, 1 the run failed (a write failed, a solver crashed, ...), 2 usage error (the command line),
//   3 bad input data (a config, model or checkpoint file missing, unreadable or malformed, or a model for
//   another task), 130 interrupted (checkpoint written).
// Results go to stdout, progress and diagnostics to stderr.
int Run(int argc, char** argv);

// Parses and validates a whole command line without doing anything else: no file is read or written, no
// thread started, nothing printed. args are the arguments after the program name (argv[1], argv[2], ...).
// Returns 2 (what Run returns for a usage error) if Run would reject the command line, else 0 (also for
// --help and --version). Never throws.
int ParseOnly(const std::vector<std::string>& args);

}  // namespace moeps::app
