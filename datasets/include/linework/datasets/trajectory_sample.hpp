// One frame of an evaluated trajectory: the estimated and the true pose of the object at
// that frame, both T_ref_obj (evaluation.hpp says how the truth is found). In evo's terms
// (github.com/MichaelGrupp/evo) ref is the trajectory's world and obj its body: the
// estimated P_k and the reference Q_k of evo_ape / evo_rpe.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>

namespace linework::datasets {

struct TrajectorySample {
  std::int64_t frame = 0;
  Eigen::Isometry3d T_ref_obj_est = Eigen::Isometry3d::Identity();   ///< P_k
  Eigen::Isometry3d T_ref_obj_true = Eigen::Isometry3d::Identity();  ///< Q_k
};

}  // namespace linework::datasets
