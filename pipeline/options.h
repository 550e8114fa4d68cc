// Options structs bound to YAML by one table per struct.
//
// An options struct is a plain struct with a commented default per field. Its binding is one
// OptionTable listing each field once: YAML key (= field name, units in the name), member,
// rule and comment. The table reads a YAML mapping into the struct (unknown keys, wrong
// types and invalid values are ConfigErrors naming the full key path), writes the struct
// back as commented YAML, and checks every rule. Cross-field rules live in the struct's own
//   void Validate() const;   // throws ConfigError naming "section.key"
// which Check() calls after the per-field rules.
//
//   struct EncodeOptions {
//     int crf = 18;  // x264 constant rate factor
//   };
//   const OptionTable<EncodeOptions>& TableOf(const EncodeOptions&) {
//     static const auto t = OptionTable<EncodeOptions>("encode")
//         .Int("crf", &EncodeOptions::crf, 0, 51, "x264 constant rate factor, 0 = lossless");
//     return t;
//   }
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "base/error.h"
#include "base/text.h"
#include "base/yaml_document.h"

namespace retarget {

template <class T>
class OptionTable {
 public:
  struct Field {
    std::string key;
    std::string comment;
    // Reads node into the field of `out`; throws ConfigError naming `path`.
    std::function<void(const YAML::Node& node, const std::string& path, T& out)> load;
    // The field's value as a YAML node.
    std::function<YAML::Node(const T& in)> save;
    // "" if the field's value keeps its rule, else what is wrong with it.
    std::function<std::string(const T& in)> check;
  };

  explicit OptionTable(std::string section) : section_(std::move(section)) {}

  const std::string& section() const { return section_; }
  const std::vector<Field>& fields() const { return fields_; }

  OptionTable& Int(std::string key, int T::*member, int min, int max, std::string comment) {
    return Add(
        std::move(key), std::move(comment),
        [member](const YAML::Node& n, const std::string& path, T& out) {
          long long v = 0;
          if (!yaml_scalar::ParseInt(n, &v) || v < INT32_MIN || v > INT32_MAX)
            ThrowTypeError(n, path, "an integer");
          out.*member = static_cast<int>(v);
        },
        [member](const T& in) { return YAML::Node(in.*member); },
        [member, min, max](const T& in) {
          const int v = in.*member;
          return v < min || v > max ? std::to_string(v) + " is out of range [" +
                                          std::to_string(min) + ", " + std::to_string(max) + "]"
                                    : std::string();
        });
  }

  OptionTable& Real(std::string key, double T::*member, double min, double max,
                    std::string comment) {
    return Add(
        std::move(key), std::move(comment),
        [member](const YAML::Node& n, const std::string& path, T& out) {
          double v = 0;
          if (!yaml_scalar::ParseReal(n, &v)) ThrowTypeError(n, path, "a number");
          out.*member = v;
        },
        [member](const T& in) { return YAML::Node(yaml_scalar::FormatReal(in.*member)); },
        [member, min, max](const T& in) {
          const double v = in.*member;
          return !(v >= min && v <= max)
                     ? yaml_scalar::FormatReal(v) + " is out of range [" +
                           yaml_scalar::FormatReal(min) + ", " + yaml_scalar::FormatReal(max) + "]"
                     : std::string();
        });
  }

  OptionTable& Bool(std::string key, bool T::*member, std::string comment) {
    return Add(
        std::move(key), std::move(comment),
        [member](const YAML::Node& n, const std::string& path, T& out) {
          bool v = false;
          if (!yaml_scalar::ParseBool(n, &v)) ThrowTypeError(n, path, "true or false");
          out.*member = v;
        },
        [member](const T& in) { return YAML::Node(in.*member ? "true" : "false"); },
        [](const T&) { return std::string(); });
  }

  OptionTable& Text(std::string key, std::string T::*member, std::string comment) {
    return Add(
        std::move(key), std::move(comment),
        [member](const YAML::Node& n, const std::string& path, T& out) {
          if (!n.IsScalar()) ThrowTypeError(n, path, "a string");
          out.*member = n.Scalar();
        },
        [member](const T& in) { return YAML::Node(in.*member); },
        [](const T&) { return std::string(); });
  }

  // A field that takes one of a fixed set of names, stored as E (an enum or a string).
  // B is T or a base of T (options structs may extend a pure algorithm's options).
  template <class E, class B>
  OptionTable& Choice(std::string key, E B::*base_member,
                      std::vector<std::pair<std::string, std::type_identity_t<E>>> names,
                      std::string comment) {
    static_assert(std::is_base_of_v<B, T>);
    E T::*member = base_member;
    std::vector<std::string> keys;
    for (const auto& [name, value] : names) keys.push_back(name);
    comment += " (" + Join(keys, ", ") + ")";
    return Add(
        std::move(key), std::move(comment),
        [member, names, keys](const YAML::Node& n, const std::string& path, T& out) {
          if (!n.IsScalar()) ThrowTypeError(n, path, "one of " + Join(keys, ", "));
          for (const auto& [name, value] : names) {
            if (name == n.Scalar()) {
              out.*member = value;
              return;
            }
          }
          throw ConfigError(yaml_scalar::Where(n) + path + ": '" + n.Scalar() + "' is not one of " +
                            Join(keys, ", ") + DidYouMean(n.Scalar(), keys));
        },
        [member, names](const T& in) {
          for (const auto& [name, value] : names)
            if (value == in.*member) return YAML::Node(name);
          return YAML::Node();
        },
        [](const T&) { return std::string(); });
  }

  // Reads a YAML mapping into `out`. `path` prefixes key paths in messages (the section).
  void Load(const YAML::Node& node, T& out) const {
    if (!node || node.IsNull()) return;
    if (!node.IsMap()) ThrowTypeError(node, section_, "a mapping of keys");
    std::vector<std::string> keys;
    for (const auto& f : fields_) keys.push_back(f.key);
    YamlReader().CheckKeys(node, section_, keys);
    for (const auto& item : node)
      Find(item.first.Scalar())->load(item.second, section_ + "." + item.first.Scalar(), out);
  }

  YAML::Node Save(const T& in) const {
    YAML::Node node(YAML::NodeType::Map);
    for (const auto& f : fields_) node[f.key] = f.save(in);
    return node;
  }

  // Every field's rule, then the struct's own Validate(), if it has one.
  void Check(const T& in) const {
    for (const auto& f : fields_) {
      const std::string problem = f.check(in);
      if (!problem.empty()) throw ConfigError(section_ + "." + f.key + ": " + problem);
    }
    if constexpr (requires { in.Validate(); }) in.Validate();
  }

  const Field* Find(const std::string& key) const {
    for (const auto& f : fields_)
      if (f.key == key) return &f;
    return nullptr;
  }

 private:
  template <class L, class S, class C>
  OptionTable& Add(std::string key, std::string comment, L load, S save, C check) {
    fields_.push_back(
        {std::move(key), std::move(comment), std::move(load), std::move(save), std::move(check)});
    return *this;
  }

  std::string section_;
  std::vector<Field> fields_;
};

// An options struct of any type seen through its table: what the configuration loader and
// the default.yaml writer work on.
struct OptionSection {
  std::string name;
  std::function<void(const YAML::Node&)> load;
  std::function<YAML::Node()> save;
  std::function<void()> check;
  std::vector<std::pair<std::string, std::string>> keys;  // key, comment
};

template <class T>
OptionSection BindSection(T& options) {
  const OptionTable<T>& table = TableOf(options);
  OptionSection s;
  s.name = table.section();
  s.load = [&options, &table](const YAML::Node& n) { table.Load(n, options); };
  s.save = [&options, &table] { return table.Save(options); };
  s.check = [&options, &table] { table.Check(options); };
  for (const auto& f : table.fields()) s.keys.emplace_back(f.key, f.comment);
  return s;
}

}  // namespace retarget
