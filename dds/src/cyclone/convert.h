// Field lists pairing each idlc-generated C struct (tdaher_<Type>) with our message struct, from
// messages.def.
// Writing builds a *view*: the C struct points into our strings and vectors (no copy), which is
// safe because dds_write serialises before it returns and never frees _release=false buffers.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "tdaher/dds/dds.h"
#include "tdaher/idl/cyclone/tdaher.h"

namespace tdaher::dds::cyclone {

// Calls f(c.field, m.field) for each field of messages.def. M is our struct, const when writing.
// (Taken samples are loaned as non-const void*.)
// clang-format off
#define TDAHER_MESSAGE(Type, suffix, writers, readers, qos) \
  template <class M, class F> void fields(tdaher_##Type& c, M& m, F&& f) {
#define TDAHER_FIELD(type, name, init) f(c.name, m.name);
#define TDAHER_END(Type) }
#include "tdaher/dds/messages.def"
// clang-format on

struct ViewField {
  void operator()(char*& c, const std::string& m) const { c = const_cast<char*>(m.c_str()); }
  void operator()(dds_sequence_float& c, const std::vector<float>& m) const {
    if (m.size() > std::numeric_limits<std::uint32_t>::max()) throw Error("sequence longer than 2^32 - 1 floats");
    c._length = c._maximum = static_cast<std::uint32_t>(m.size());
    c._buffer = const_cast<float*>(m.data());
    c._release = false;
  }
  template <class C, class M>
  requires std::is_enum_v<C> && std::is_enum_v<M>
  void operator()(C& c, const M& m) const { c = static_cast<C>(m); }  // the IDL's enums, by value
  template <class S> void operator()(S& c, const S& m) const { c = m; }
};

struct CopyField {
  void operator()(char* const& c, std::string& m) const { m.assign(c != nullptr ? c : ""); }
  void operator()(const dds_sequence_float& c, std::vector<float>& m) const {
    m.assign(c._buffer, c._buffer + c._length);  // reuses m's capacity
  }
  template <class C, class M>
  requires std::is_enum_v<C> && std::is_enum_v<M>
  void operator()(const C& c, M& m) const { m = static_cast<M>(c); }
  template <class S> void operator()(const S& c, S& m) const { m = c; }
};

template <class C, class M> C view(const M& m) {
  C c{};
  fields(c, m, ViewField{});
  return c;
}
template <class C, class M> void copy_from(C& c, M& m) { fields(c, m, CopyField{}); }

// The C struct and topic descriptor of each message struct.
template <class M> struct WireOf;
// clang-format off
#define TDAHER_MESSAGE(Type, suffix, writers, readers, qos)                              \
  template <> struct WireOf<Type> {                                                     \
    using type = tdaher_##Type;                                                         \
    static const dds_topic_descriptor_t* desc() { return &tdaher_##Type##_desc; }       \
  };
#include "tdaher/dds/messages.def"
// clang-format on

}  // namespace tdaher::dds::cyclone
