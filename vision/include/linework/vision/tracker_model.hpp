// Tracker models from the Environment DB: one ViSP .cao model for an object together with
// the objects mounted on it, in the object's frame.
//
// Why: a model-based tracker needs edges that constrain all six degrees of freedom. A
// long bar such as the crossarm alone constrains its position along its own axis only
// through its end faces (small in the image, often occluded by the tool); the insulators
// standing on it (children of the crossarm in the DB) pin that direction down. Tracking
// the rigid assembly "crossarm + insulators" gives the crossarm's pose (its frame is
// the assembly's frame).
//
// Each descendant's model (Environment::trackerModel) is mapped into the root object's
// frame by T_root_child = relativePose(root, child) (points transformed; lines, faces,
// cylinders and circles re-indexed; names prefixed "<child>/"). The DB's poses are what
// the tracker then believes about the assembly: an insulator that is really placed
// elsewhere biases the tracked pose.
#pragma once

#include <string>

#include <linework/models/environment.hpp>
#include <linework/models/mesh.hpp>

namespace linework::vision {

/// The tracker model of `object` merged with those of its descendants (depth levels of
/// children: 0 = the object alone, 1 = with its children, ...; -1 = all). Objects
/// without a tracker model or a mesh contribute nothing. Throws std::out_of_range for an
/// unknown object and models::ParseError when a model file cannot be read.
models::CaoModel assemblyTrackerModel(const models::Environment& environment,
                                      const std::string& object, int depth = -1);

/// Appends `part` mapped by T_root_part into `root` (see the file comment); names of
/// the part's elements get `prefix` in front.
void appendCao(models::CaoModel& root, const models::CaoModel& part,
               const Eigen::Isometry3d& T_root_part, const std::string& prefix = "");

}  // namespace linework::vision
