#pragma once
// A YAML-like configuration tree that remembers where every value came from.
// yaml-cpp's own nodes lose their marks when cloned and rewrite the document when re-seated,
// so configs are converted once into this plain value type and composed, overridden and decoded here.
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace athletes::config {

/// Where a value was written: a file (or "<command line>") with 1-based line and column.
struct Mark {
  std::shared_ptr<const std::string> source;
  int line = 0;
  int column = 0;

  std::string str() const;  // "file:line:col", or "<built-in default>"
};

class Node {
 public:
  enum class Kind { Null, Scalar, Sequence, Map };
  struct Entry;

  Node() = default;
  static Node scalar(std::string value, Mark mark = {}, bool quoted = false);
  static Node sequence(Mark mark = {});
  static Node map(Mark mark = {});

  Kind kind() const { return kind_; }
  bool is_null() const { return kind_ == Kind::Null; }
  bool is_scalar() const { return kind_ == Kind::Scalar; }
  bool is_sequence() const { return kind_ == Kind::Sequence; }
  bool is_map() const { return kind_ == Kind::Map; }
  std::string_view kind_name() const;

  const Mark& mark() const { return mark_; }
  void set_mark(Mark m) { mark_ = std::move(m); }

  // Scalars. `quoted` records that the text was written in quotes, so "1" stays a string.
  const std::string& text() const { return text_; }
  bool quoted() const { return quoted_; }

  // Sequences.
  const std::vector<Node>& items() const { return items_; }
  std::vector<Node>& items() { return items_; }
  void push_back(Node n);  // (defined below: moving a Node needs the complete Entry)

  // Maps keep insertion order (a resolved config prints in the order it was written).
  const std::vector<Entry>& entries() const { return entries_; }
  std::vector<Entry>& entries() { return entries_; }
  const Node* find(std::string_view key) const;
  Node* find(std::string_view key);
  /// Sets key to value, keeping the position of an existing key.
  Node& set(std::string key, Node value, Mark key_mark = {});
  bool erase(std::string_view key);

 private:
  Kind kind_ = Kind::Null;
  Mark mark_;
  std::string text_;
  bool quoted_ = false;
  std::vector<Node> items_;
  std::vector<Entry> entries_;  // std::vector allows the incomplete Entry here (C++17)
};

struct Node::Entry {
  std::string key;
  Mark key_mark;
  Node value;
};

inline void Node::push_back(Node n) { items_.push_back(std::move(n)); }

/// Deep merge: maps merge key by key (overlay wins), anything else is replaced by the overlay.
void merge_into(Node& base, const Node& overlay);

}  // namespace athletes::config
