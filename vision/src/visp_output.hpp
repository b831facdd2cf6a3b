// ViSP writes to std::cout and std::cerr on its own: vpMbTracker::loadCAOModel prints its
// "> N points" summary for the top-level model whatever `verbose` says, loadConfigFile
// echoes the XML's settings, and vpMbGenericTracker::track prints "Error in KLT tracking:
// ..." when KLT has no points left (a loss the tracker reports as its status anyway).
// withVispOutputLogged runs a ViSP call with both streams redirected and writes what was
// printed to Linework's log at debug level (component "visp"), one message per line, so a
// command's stdout holds only its own results.
//
// The two streams are process-wide: redirected calls are serialised by one mutex, and
// whatever another thread writes to std::cout or std::cerr during one goes to the debug
// log too. Linework's libraries write neither (they log); the commands print from their
// main thread, around, not during, the calls wrapped here.
#pragma once

#include <functional>

namespace linework::vision {

/// Runs `call` with std::cout and std::cerr captured (see above); the streams are restored
/// and the captured lines logged also when `call` throws, and the exception propagates.
void withVispOutputLogged(const std::function<void()>& call);

}  // namespace linework::vision
