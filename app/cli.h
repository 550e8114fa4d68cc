// The command line (docs/command-line.md): parses, runs the chosen command, returns the exit code.
// Errors propagate as exceptions to main(), which prints them once.
#pragma once

namespace retarget {
int RunCommandLine(int argc, char** argv);
}
