// Field lists pairing each fastddsgen-generated class (namespace ::tdaher) with our message
// struct (tdaher::dds), from messages.def. One list per type serves both directions: f(wire_field, our_field).
#pragma once

#include <type_traits>
#include <utility>

#include "tdaher/dds/dds.h"
#include "tdaher/idl/fastdds/tdaherPubSubTypes.h"

namespace tdaher::dds::fastdds {

// Calls f(w.field(), m.field) for each field of messages.def. M is the message struct, const when
// writing.
// clang-format off
#define TDAHER_MESSAGE(Type, suffix, writers, readers, qos) \
  template <class M, class F> void fields(::tdaher::Type& w, M& m, F&& f) {
#define TDAHER_FIELD(type, name, init) f(w.name(), m.name);
#define TDAHER_END(Type) }
#include "tdaher/dds/messages.def"
// clang-format on

// The IDL's enums are generated types of their own: converted by value.
template <class W, class M> void assign(W& w, const M& m) {
  if constexpr (std::is_enum_v<W>)
    w = static_cast<W>(m);
  else
    w = m;
}

// Copy-assignment reuses the wire object's buffers from the previous write.
template <class W, class M> void to_wire(const M& m, W& w) {
  fields(w, m, [](auto& wf, const auto& mf) { assign(wf, mf); });
}

// Swapping moves the data out without a copy and hands `m`'s old buffers to the wire object,
// which the next deserialisation reuses.
template <class W, class M> void from_wire(W& w, M& m) {
  fields(w, m, [](auto& wf, auto& mf) {
    if constexpr (std::is_enum_v<std::remove_reference_t<decltype(mf)>>) {
      assign(mf, wf);
    } else {
      using std::swap;
      swap(wf, mf);
    }
  });
}

// The generated class and PubSubType of each message struct.
template <class M> struct WireOf;
// clang-format off
#define TDAHER_MESSAGE(Type, suffix, writers, readers, qos) \
  template <> struct WireOf<Type> {                         \
    using type = ::tdaher::Type;                            \
    using pubsub = ::tdaher::Type##PubSubType;              \
  };
#include "tdaher/dds/messages.def"
// clang-format on

}  // namespace tdaher::dds::fastdds
