#include "mapalign/wire/dds_node.h"

#include "mapalign/core.h"

namespace mapalign::wire {

const dds_topic_descriptor_t* DescriptorOf(const std::string& t) {
  if (t == kMapsTopic) return &mapalign_wire_MapSample_desc;
  if (t == kRequestsTopic) return &mapalign_wire_AlignmentRequest_desc;
  if (t == kArrangementsTopic) return &mapalign_wire_ArrangementSample_desc;
  if (t == kHypothesesTopic || t == kWorkTopic) return &mapalign_wire_HypothesisBatch_desc;
  if (t == kScoresTopic) return &mapalign_wire_ScoreBatch_desc;
  if (t == kResultsTopic) return &mapalign_wire_AlignmentResultSample_desc;
  if (t == kScorersTopic) return &mapalign_wire_ScorerStatus_desc;
  if (t == kRobotMapsTopic) return &mapalign_wire_RobotMapSample_desc;
  if (t == kPlacementsTopic) return &mapalign_wire_PlacementSample_desc;
  if (t == kStatusTopic) return &mapalign_wire_NodeStatus_desc;
  throw Error(Error::Kind::kInternal, "no pipeline type for topic " + t);
}

Node::Node(int domain) : domain_(domain), participant_(domain), waitset_(participant_) {}

const Topic& Node::TopicNamed(const std::string& name) {
  std::unique_ptr<Topic>& topic = topics_[name];
  if (!topic) topic = std::make_unique<Topic>(participant_, DescriptorOf(name), name);
  return *topic;
}

Reader& Node::Subscribe(const std::string& topic) {
  readers_.push_back(std::make_unique<Reader>(TopicNamed(topic)));
  waitset_.Attach(*readers_.back());
  return *readers_.back();
}

Writer& Node::Publish(const std::string& topic) {
  writers_.push_back(std::make_unique<Writer>(TopicNamed(topic)));
  return *writers_.back();
}

}  // namespace mapalign::wire
