#include "athletes/config/yaml.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "athletes/config/error.hpp"

namespace athletes::config {
namespace {

constexpr int kMaxDepth = 64;             // configs are shallow; deeper means a loop or an attack
constexpr std::size_t kMaxNodes = 200000;  // bounds alias expansion ("billion laughs")

Mark make_mark(const std::shared_ptr<const std::string>& source, const YAML::Mark& m) {
  return Mark{source, m.line + 1, m.column + 1};
}

// Rejects what yaml-cpp would accept or crash on but a person never meant as YAML.
void precheck(std::string_view text, const std::shared_ptr<const std::string>& source) {
  int line = 1, column = 1;
  bool at_line_start = true;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == 0 || (c < 0x20 && c != '\n' && c != '\r' && c != '\t'))
      throw ConfigError(Mark{source, line, column}, "",
                        "the file contains binary data (control byte " + std::to_string(c) + "), not YAML text");
    if (c >= 0x80) {  // validate UTF-8
      int len = (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
      bool ok = len > 0 && i + len <= text.size();
      for (int k = 1; ok && k < len; ++k) ok = (static_cast<unsigned char>(text[i + k]) >> 6) == 0x2;
      if (!ok) throw ConfigError(Mark{source, line, column}, "", "the file is not valid UTF-8 text (binary data?)");
      i += len - 1;
    }
    if (c == '\t' && at_line_start)
      throw ConfigError(Mark{source, line, column}, "", "a tab is used for indentation; YAML allows only spaces");
    if (c == '\n') {
      ++line;
      column = 1;
      at_line_start = true;
      continue;
    }
    if (c != ' ' && c != '\t') at_line_start = false;
    ++column;
  }
}

// yaml-cpp accepts a quoted scalar left open at the end of the file; YAML does not. A quote
// opens a quoted scalar only where a node starts — a line's first character (unless the line
// continues the plain scalar of the line before: more indented, after a line that ended in a
// value), after "- ", ": ", "? ", and in flow collections after "[", "{" or "," — elsewhere it
// is a character of a plain scalar like any other. (Found by fuzzing: plain values with quotes
// inside were refused once written back on one line.)
void check_quotes_closed(std::string_view text, const std::shared_ptr<const std::string>& source) {
  int line = 1, column = 1, open_line = 0, open_column = 0;
  char quote = 0;
  char prev = '\n';
  bool comment = false;
  bool node_start = true;
  int flow_depth = 0;
  // The line being read: its indentation, whether its first character was reached, and whether
  // it ended where a node follows (":" or "-" last); and the last content line's.
  int indent = 0, last_indent = -1;
  bool at_line_start = true, ends_open = true, last_ends_open = true;
  auto separated = [&](std::size_t i) {
    return i + 1 >= text.size() || text[i + 1] == ' ' || text[i + 1] == '\n' || text[i + 1] == '\t';
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (at_line_start && quote == 0 && !comment && c != ' ' && c != '\n') {
      at_line_start = false;
      if (c != '#') node_start = flow_depth > 0 || last_ends_open || indent <= last_indent;
    }
    if (quote == '"') {
      if (c == '\\') {
        ++i;
        ++column;
      } else if (c == '"') {
        quote = 0;
      }
    } else if (quote == '\'') {
      if (c == '\'' && i + 1 < text.size() && text[i + 1] == '\'') {
        ++i;
        ++column;
      } else if (c == '\'') {
        quote = 0;
      }
    } else if (comment) {
    } else if (c == '#' && (prev == ' ' || prev == '\n' || prev == '\t')) {
      comment = true;
    } else if ((c == '"' || c == '\'') && node_start) {
      quote = c;
      open_line = line;
      open_column = column;
      node_start = false;
      ends_open = false;
    } else if ((c == '[' || c == '{') && node_start) {
      ++flow_depth;
    } else if ((c == ']' || c == '}') && flow_depth > 0) {
      --flow_depth;
      node_start = false;
    } else if (c == ',' && flow_depth > 0) {
      node_start = true;
    } else if ((c == ':' || c == '-' || c == '?') && separated(i)) {
      node_start = true;
      ends_open = true;
    } else if (c != ' ' && c != '\t' && c != '\n') {
      node_start = false;
      ends_open = false;
    }
    prev = c;
    if (c == '\n') {
      comment = false;
      if (!at_line_start && quote == 0) {  // a content line ended
        last_indent = indent;
        last_ends_open = ends_open;
      }
      indent = 0;
      at_line_start = quote == 0;
      ends_open = true;
      ++line;
      column = 1;
    } else {
      if (at_line_start && c == ' ') ++indent;
      ++column;
    }
  }
  if (quote)
    throw ConfigError(Mark{source, open_line, open_column}, "",
                      std::string("malformed YAML: the ") + (quote == '"' ? "double" : "single") +
                          "-quoted string opened here is never closed");
}

struct DocumentCounter : YAML::EventHandler {
  YAML::Mark first_document;
  int documents = 0;
  void OnDocumentStart(const YAML::Mark& mark) override {
    if (documents++ == 0) first_document = mark;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

// A config is one document. At most two are read, so a parser that never advances cannot hang us.
void count_documents(std::string_view text, const std::shared_ptr<const std::string>& source) {
  std::stringstream in{std::string(text)};
  YAML::Parser parser(in);
  DocumentCounter counter;
  if (!parser.HandleNextDocument(counter)) return;
  DocumentCounter probe;
  if (parser.HandleNextDocument(probe))
    throw ConfigError(make_mark(source, probe.first_document), "", "expected one YAML document, found more (several documents, or content after the first one ended)");
}

struct Converter {
  std::shared_ptr<const std::string> source;
  std::size_t nodes = 0;

  Node convert(const YAML::Node& y, int depth) {
    const Mark mark = make_mark(source, y.Mark());
    if (depth > kMaxDepth)
      throw ConfigError(mark, "", "nesting deeper than " + std::to_string(kMaxDepth) + " levels (an alias loop?)");
    if (++nodes > kMaxNodes)
      throw ConfigError(mark, "", "more than " + std::to_string(kMaxNodes) + " values (runaway alias expansion?)");
    switch (y.Type()) {
      case YAML::NodeType::Undefined:
      case YAML::NodeType::Null: {
        Node n;
        n.set_mark(mark);
        return n;
      }
      case YAML::NodeType::Scalar:
        return Node::scalar(y.Scalar(), mark, y.Tag() == "!");
      case YAML::NodeType::Sequence: {
        Node n = Node::sequence(mark);
        for (const auto& item : y) n.push_back(convert(item, depth + 1));
        return n;
      }
      case YAML::NodeType::Map: {
        Node n = Node::map(mark);
        for (const auto& kv : y) {
          const Mark key_mark = make_mark(source, kv.first.Mark());
          if (!kv.first.IsScalar())
            throw ConfigError(key_mark, "", "a mapping key must be a plain name, not " +
                                                std::string(kv.first.IsMap() ? "a mapping" : "a list or null"));
          const std::string key = kv.first.Scalar();
          if (n.find(key))
            throw ConfigError(key_mark, key, "duplicate key '" + key + "' (it appears earlier in the same mapping)");
          n.set(key, convert(kv.second, depth + 1), key_mark);
        }
        return n;
      }
    }
    return Node{};
  }
};

}  // namespace

namespace {
// YAML's line breaks are \n, \r\n and a lone \r; yaml-cpp keeps a lone \r inside plain scalars
// (found by fuzzing: "0.0\r\r" read as a string with carriage returns, one fewer each time it was
// written and read again). Every break becomes \n first, so lines and values are YAML's.
std::string normalize_line_breaks(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '\r') out.push_back(text[i]);
    else if (i + 1 == text.size() || text[i + 1] != '\n') out.push_back('\n');
  }
  return out;
}

Node parse(std::string_view raw, const std::string& source_name, bool allow_null) {
  const std::string normalized = normalize_line_breaks(raw);
  const std::string_view text = normalized;
  auto source = std::make_shared<const std::string>(source_name);
  precheck(text, source);
  check_quotes_closed(text, source);
  YAML::Node doc;
  try {
    // Not YAML::LoadAll: yaml-cpp 0.7's LoadAll loops forever on input as small as ",".
    count_documents(text, source);
    doc = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw ConfigError(make_mark(source, e.mark), "", "malformed YAML: " + e.msg);
  }
  if (doc.IsNull() && !allow_null) throw ConfigError(Mark{source, 1, 1}, "", "the config is empty (expected a mapping of keys)");
  Converter c{source};
  try {
    return c.convert(doc, 0);
  } catch (const YAML::Exception& e) {
    throw ConfigError(make_mark(source, e.mark), "", "malformed YAML: " + e.msg);
  }
}

}  // namespace

Node parse_yaml(std::string_view text, const std::string& source_name) { return parse(text, source_name, false); }
Node parse_yaml_value(std::string_view text, const std::string& source_name) { return parse(text, source_name, true); }

Node parse_yaml_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(Mark{std::make_shared<const std::string>(file.string()), 0, 0}, "", "cannot open the file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_yaml(ss.str(), file.string());
}

namespace {
// A control character (a carriage return, a tab, ...) is written escaped in double quotes: in a
// plain scalar it would not read back as itself.
bool has_control_characters(const std::string& t) {
  for (unsigned char c : t)
    if (c < 0x20 || c == 0x7f) return true;
  return false;
}

// A string whose plain form would read back as a number, a bool or null keeps its quotes.
bool needs_quotes(const std::string& t) {
  if (t.empty()) return true;
  static const char* words[] = {"true", "false", "True", "False", "TRUE", "FALSE", "null", "Null", "NULL", "~",
                                "yes", "no", "on", "off", "Yes", "No", "On", "Off", ".inf", "-.inf", ".nan"};
  for (const char* w : words)
    if (t == w) return true;
  char* end = nullptr;
  std::strtod(t.c_str(), &end);
  return end && *end == 0;
}

bool all_scalars(const Node& n) {
  for (const auto& i : n.items())
    if (!i.is_scalar() && !i.is_null()) return false;
  return true;
}

void emit(YAML::Emitter& out, const Node& n) {
  switch (n.kind()) {
    case Node::Kind::Null: out << YAML::Null; break;
    case Node::Kind::Scalar:
      // Strings that would read back as something else (a number, a bool, null) keep their quotes.
      if ((n.quoted() && needs_quotes(n.text())) || has_control_characters(n.text())) out << YAML::DoubleQuoted << n.text();
      else out << n.text();
      break;
    case Node::Kind::Sequence:
      if (all_scalars(n)) out << YAML::Flow;
      out << YAML::BeginSeq;
      for (const auto& i : n.items()) emit(out, i);
      out << YAML::EndSeq;
      break;
    case Node::Kind::Map:
      if (n.entries().empty()) out << YAML::Flow;
      out << YAML::BeginMap;
      for (const auto& e : n.entries()) {
        out << YAML::Key << e.key << YAML::Value;
        emit(out, e.value);
      }
      out << YAML::EndMap;
      break;
  }
}
}  // namespace

std::string emit_yaml(const Node& node) {
  YAML::Emitter out;
  out.SetIndent(2);
  emit(out, node);
  return std::string(out.c_str()) + "\n";
}

}  // namespace athletes::config
