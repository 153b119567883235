// Fitting an actor's arm onto our arm's joints. Our elbow bends about one
// axis fixed in the upper arm and turns the forearm about its bone; our
// wrist bends in flexion (an axis fixed in the forearm) then deviation (one
// fixed in the hand) and does not twist (anat::set_arm, the two-axis joints
// the fuser's relative-heading constraints rely on). A captured skeleton's
// arm often is not that: CMU's elbow hinge is tilted against our flexion
// axis by up to 30° once the rest poses are aligned, and hand joints carry
// the forearm's pronation. Played as they are, such joints are not a pose
// our trainee can take, and no sensor model of it would agree with them.
//
// So, keeping where the actor's limbs point:
//  1. per clip and arm, the hinge's tilt against ours is measured over the
//     frames with a bent elbow (elbow_hinge_turn), and the upper arm turns
//     about its own bone by it in every frame, the forearm back by as much
//     (its world rotation is unchanged): the actor's hinge becomes ours.
//     One constant turn, not one per frame, so the motion stays as smooth
//     as the clip (a per-frame turn spins the upper arm wherever the elbow
//     passes straight); what is not a tilted hinge stays as it was;
//  2. per frame, the wrist is split into twist about the forearm's bone,
//     flexion and deviation; the twist moves onto the forearm (pronation
//     belongs to the forearm, where a forearm tracker sees it). Near ±90°
//     of wrist flexion, where the split is undefined, the move fades out.
// Every segment points where the actor's did; the hand's world rotation,
// and with it every finger's, is unchanged.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "fusion/skeleton.hpp"

namespace demtrack::sim {

/// The turn (rad, about the upper arm's bone) that carries the hinge of
/// these forearm local rotations (forearm frame → upper arm frame, one per
/// frame) onto our elbow's flexion axis: the bent frames' bend directions
/// against ours, averaged with weight sin²(bend). 0 when no frame bends
/// by 20° or more, or for an arm whose upper-arm, forearm and hand bone
/// axes are not parallel at rest.
double elbow_hinge_turn(const skel::Skeleton& s, skel::Side side,
                        const std::vector<Eigen::Quaterniond>& forearm);

/// One frame's local rotations (joint frame → parent frame) of one arm;
/// nullptr for a joint the clip does not drive (upper arm: step 1 is
/// skipped; wrist: step 2 is). Arms whose upper-arm, forearm and hand bone
/// axes are not parallel at rest are left as they are.
void fit_arm_to_joints(const skel::Skeleton& s, skel::Side side, double hinge_turn,
                       Eigen::Quaterniond* upper_arm, Eigen::Quaterniond& forearm,
                       Eigen::Quaterniond* wrist);

}  // namespace demtrack::sim
