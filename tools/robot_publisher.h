// What `mapalign publish` and `mapalign replay` share: a robot's map onto the wire, the
// project's way (mapalign/robot_maps) or the ROS 2 way (an OccupancyGrid on rt/<robot>/map).
#pragma once

#include <map>
#include <memory>
#include <string>

#include "mapalign/formats.h"
#include "mapalign/wire/convert.h"

namespace mapalign::cli {

class RobotPublisher {
 public:
  RobotPublisher(const wire::Participant& participant, bool ros);
  // Writes the map (a map without a metric frame gets 0.05 m/px at the origin on the ROS 2 way,
  // which has no other). Returns the bytes written (the encoded pixels or cells).
  size_t Publish(const std::string& robot, const MapImage& image,
                 const std::optional<MapFrame>& frame, wire::RosTime stamp);
  // Waits until some reader of `robot`'s topic matches (the fleet); false on timeout.
  bool WaitForReader(const std::string& robot, int64_t timeout_ms);
  // Waits until every matched reader has acknowledged what was written.
  void WaitForAcks(int64_t timeout_ms);

 private:
  wire::Writer& WriterFor(const std::string& robot);

  const wire::Participant& participant_;
  bool ros_;
  struct Channel {
    std::unique_ptr<wire::Topic> topic;
    std::unique_ptr<wire::Writer> writer;
  };
  std::map<std::string, Channel> channels_;  // by topic name
};

wire::RosTime RosNow();

}  // namespace mapalign::cli
