#include "subcommand.h"

#include <google/protobuf/text_format.h>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace mapalign::cli {
namespace {

std::vector<Subcommand>& Registry() {
  static std::vector<Subcommand> registry;
  return registry;
}

// Where the field `dotted` (e.g. "interpreter.free_erode_kernel") is set in the text-format
// file `path`, as "line:column" (1-based), or "" when it is not set there.
std::string FieldLocation(const std::string& path, const std::string& dotted) {
  std::ifstream file(path, std::ios::binary);
  std::stringstream text;
  text << file.rdbuf();
  proto::AlignOptions parsed;
  google::protobuf::TextFormat::ParseInfoTree tree;
  google::protobuf::TextFormat::Parser parser;
  parser.WriteLocationsTo(&tree);
  if (!parser.ParseFromString(text.str(), &parsed)) return "";
  const google::protobuf::Descriptor* type = proto::AlignOptions::descriptor();
  const google::protobuf::TextFormat::ParseInfoTree* node = &tree;
  std::stringstream parts(dotted);
  std::string name;
  std::vector<std::string> names;
  while (std::getline(parts, name, '.')) names.push_back(name);
  for (size_t k = 0; k < names.size(); ++k) {
    const google::protobuf::FieldDescriptor* field =
        type ? type->FindFieldByName(names[k]) : nullptr;
    if (field == nullptr || node == nullptr) return "";
    if (k + 1 == names.size()) {
      const auto location = node->GetLocation(field, field->is_repeated() ? 0 : -1);
      if (location.line < 0) return "";
      return std::to_string(location.line + 1) + ":" + std::to_string(location.column + 1);
    }
    node = node->GetTreeForNested(field, field->is_repeated() ? 0 : -1);
    type = field->message_type();
  }
  return "";
}

}  // namespace

int ExitCodeFor(Error::Kind kind) {
  switch (kind) {
    case Error::Kind::kUsage:
    case Error::Kind::kConfig:
      return kExitUsage;
    case Error::Kind::kInput:
      return kExitInput;
    case Error::Kind::kInternal:
      break;
  }
  return kExitInternal;
}

bool Register(const Subcommand& subcommand) {
  Registry().push_back(subcommand);
  return true;
}

std::vector<Subcommand> Registered() {
  std::vector<Subcommand> all = Registry();
  std::sort(all.begin(), all.end(),
            [](const Subcommand& a, const Subcommand& b) { return a.name < b.name; });
  return all;
}

proto::AlignOptions LoadConfig(const std::string& config_path, int threads) {
  proto::AlignOptions options;
  if (config_path.empty()) {
    options = DefaultOptions();
  } else {
    try {
      options = LoadOptions(config_path);
    } catch (const Error& e) {
      // A bad value is reported as "FILE: field rule"; point at the field in the file.
      const std::string message = e.what(), prefix = config_path + ": ";
      if (e.kind() != Error::Kind::kConfig || message.rfind(prefix, 0) != 0) throw;
      const std::string rest = message.substr(prefix.size());
      const std::string field = rest.substr(0, rest.find(' '));
      const std::string at = FieldLocation(config_path, field);
      if (at.empty()) throw;
      throw Error(Error::Kind::kConfig, config_path + ":" + at + ": " + rest);
    }
  }
  if (threads >= 0) options.mutable_scorer()->set_threads(static_cast<uint32_t>(threads));
  ValidateOptions(options, config_path.empty() ? "--threads" : config_path + " with --threads");
  return options;
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error(Error::Kind::kInput, path + ": cannot open for writing");
  out << text;
  out.close();
  if (!out) throw Error(Error::Kind::kInput, path + ": write failed");
}

}  // namespace mapalign::cli
