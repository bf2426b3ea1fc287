#include "robot_publisher.h"

#include <chrono>

namespace mapalign::cli {

RobotPublisher::RobotPublisher(const wire::Participant& participant, bool ros)
    : participant_(participant), ros_(ros) {}

wire::Writer& RobotPublisher::WriterFor(const std::string& robot) {
  const std::string name = ros_ ? "rt/" + robot + "/map" : wire::kRobotMapsTopic;
  Channel& c = channels_[name];
  if (!c.writer) {
    c.topic = std::make_unique<wire::Topic>(
        participant_,
        ros_ ? &nav_msgs_msg_dds__OccupancyGrid__desc : &mapalign_wire_RobotMapSample_desc, name);
    c.writer = std::make_unique<wire::Writer>(*c.topic);
  }
  return *c.writer;
}

size_t RobotPublisher::Publish(const std::string& robot, const MapImage& image,
                               const std::optional<MapFrame>& frame, wire::RosTime stamp) {
  wire::Writer& writer = WriterFor(robot);
  if (!ros_) {
    wire::RobotMapOut out(robot, image, frame, stamp);
    writer.Write(out.sample());
    return out.sample()->pixels._length;
  }
  MapFrame f;
  if (frame) {
    f = *frame;
  } else {
    f.resolution = 0.05;
  }
  f.frame_id = robot + "/map";
  const OccupancyGrid grid = ImageToGrid(image, f);
  wire::OccupancyGridOut out(grid, stamp);
  writer.Write(out.sample());
  return grid.cells.size();
}

bool RobotPublisher::WaitForReader(const std::string& robot, int64_t timeout_ms) {
  return WriterFor(robot).WaitMatched(1, timeout_ms);
}

void RobotPublisher::WaitForAcks(int64_t timeout_ms) {
  for (auto& [name, c] : channels_) (void)dds_wait_for_acks(c.writer->get(), DDS_MSECS(timeout_ms));
}

wire::RosTime RosNow() {
  const auto since = std::chrono::system_clock::now().time_since_epoch();
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(since).count();
  return {static_cast<int32_t>(ns / 1000000000), static_cast<uint32_t>(ns % 1000000000)};
}

}  // namespace mapalign::cli
