// The exit codes of cubexr-probe, the contract scripts and tests rely on (also in --help).
#pragma once

namespace cubexr::tools::probe {

constexpr int kExitOk = 0;            // ran to the end (--frames, --duration, signal, or EXITING)
constexpr int kExitUsage = 2;         // bad command line
constexpr int kExitNoRuntime = 3;     // no runtime, or the instance or the HMD system failed
constexpr int kExitRuntimeError = 4;  // an OpenXR call failed later (session, actions, loop, loss)

}  // namespace cubexr::tools::probe
