// Where MoveVF's settle phase begins in a run folder's movevf.dat (what `linework tune-vf`
// shades and splits the time to converge by).
//
// The run report does not carry the phase boundary (MoveVFSummary::settle_start_s is not
// among the ArmController's results), but movevf.dat shows it: MoveVF writes one row per
// camera frame in the servo (approach) phase and one row per settle decision in the settle
// phase (servo/move_vf.hpp, "Settle"). In the servo phase two rows are at most
// max_lost_frames + 1 = 6 frame periods apart (lost frames write no row); the first settle
// decision comes settle_wait_frames + settle_batch_frames = 25 periods after the hand-over
// (the defaults; the sheet cannot set them). So: the period is the smallest step between
// rows, and the settle phase begins at the row before the first step longer than
// kSettleGapPeriods periods (its time is MoveVFSummary::settle_start_s, the last servo frame).
#pragma once

#include <utility>
#include <vector>

namespace linework::apps {

/// Between the servo phase's 6 and the settle phase's 25 periods (file comment).
constexpr double kSettleGapPeriods = 12.0;

/// The index of the row at which the settle phase began in `curve` ((t_s, error_px) rows in
/// time order, as movevf.dat); -1 when no step is that long (no settle phase seen: MoveVF
/// stopped in the servo phase, or the curve has fewer than 3 rows).
int settleStartRow(const std::vector<std::pair<double, double>>& curve);

}  // namespace linework::apps
