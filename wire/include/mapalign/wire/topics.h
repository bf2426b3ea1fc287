// The pipeline's topic names (README "Distributed pipeline"), apart from dds.h so that
// DDS-free code (coordinator::JobTable) can name a topic in its log lines.
#pragma once

namespace mapalign::wire {

// Topic names: all under one prefix.
inline constexpr const char* kMapsTopic = "mapalign/maps";
inline constexpr const char* kArrangementsTopic = "mapalign/arrangements";
inline constexpr const char* kRequestsTopic = "mapalign/requests";
inline constexpr const char* kHypothesesTopic = "mapalign/hypotheses";
inline constexpr const char* kWorkTopic = "mapalign/work";
inline constexpr const char* kScoresTopic = "mapalign/scores";
inline constexpr const char* kResultsTopic = "mapalign/results";
inline constexpr const char* kScorersTopic = "mapalign/scorers";
inline constexpr const char* kRobotMapsTopic = "mapalign/robot_maps";
inline constexpr const char* kPlacementsTopic = "mapalign/placements";
// Every node's health (NodeStatus, wire/status.h): `mapalign status`.
inline constexpr const char* kStatusTopic = "mapalign/status";
// ROS 2 topics (ros2-wire-notes.md): robots' maps rt/<ns>/map; what the fleet publishes.
inline constexpr const char* kRosTfStaticTopic = "rt/tf_static";
inline constexpr const char* kRosMergedMapTopic = "rt/map_merged";

}  // namespace mapalign::wire
