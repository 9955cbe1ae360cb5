#include "athletes/config/node.hpp"

namespace athletes::config {

std::string Mark::str() const {
  if (!source) return "<built-in default>";
  if (line <= 0) return *source;
  return *source + ":" + std::to_string(line) + ":" + std::to_string(column);
}

Node Node::scalar(std::string value, Mark mark, bool quoted) {
  Node n;
  n.kind_ = Kind::Scalar;
  n.text_ = std::move(value);
  n.mark_ = std::move(mark);
  n.quoted_ = quoted;
  return n;
}

Node Node::sequence(Mark mark) {
  Node n;
  n.kind_ = Kind::Sequence;
  n.mark_ = std::move(mark);
  return n;
}

Node Node::map(Mark mark) {
  Node n;
  n.kind_ = Kind::Map;
  n.mark_ = std::move(mark);
  return n;
}

std::string_view Node::kind_name() const {
  switch (kind_) {
    case Kind::Null: return "null";
    case Kind::Scalar: return "a scalar";
    case Kind::Sequence: return "a list";
    case Kind::Map: return "a mapping";
  }
  return "?";
}

const Node* Node::find(std::string_view key) const {
  if (kind_ != Kind::Map) return nullptr;
  for (const auto& e : entries())
    if (e.key == key) return &e.value;
  return nullptr;
}

Node* Node::find(std::string_view key) {
  if (kind_ != Kind::Map) return nullptr;
  for (auto& e : entries())
    if (e.key == key) return &e.value;
  return nullptr;
}

Node& Node::set(std::string key, Node value, Mark key_mark) {
  if (kind_ != Kind::Map) {
    kind_ = Kind::Map;
    text_.clear();
    items_.clear();
  }
  for (auto& e : entries())
    if (e.key == key) {
      e.value = std::move(value);
      return e.value;
    }
  entries().push_back(Entry{std::move(key), std::move(key_mark), std::move(value)});
  return entries().back().value;
}

bool Node::erase(std::string_view key) {
  if (kind_ != Kind::Map) return false;
  auto& es = entries();
  for (auto it = es.begin(); it != es.end(); ++it)
    if (it->key == key) {
      es.erase(it);
      return true;
    }
  return false;
}

void merge_into(Node& base, const Node& overlay) {
  if (base.is_map() && overlay.is_map()) {
    for (const auto& e : overlay.entries()) {
      if (Node* existing = base.find(e.key)) merge_into(*existing, e.value);
      else base.set(e.key, e.value, e.key_mark);
    }
    return;
  }
  base = overlay;
}

}  // namespace athletes::config
