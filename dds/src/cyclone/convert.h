// Field lists pairing each idlc-generated C struct (tdaher_<Type>) with our message struct.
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

// M is our struct, const when writing. (Taken samples are loaned as non-const void*.)
template <class M, class F> void fields(tdaher_Episode& c, M& m, F&& f) {
  f(c.run, m.run); f(c.run_id, m.run_id); f(c.actor_id, m.actor_id); f(c.episode_seq, m.episode_seq);
  f(c.policy_version, m.policy_version); f(c.obs_dim, m.obs_dim); f(c.goal_dim, m.goal_dim);
  f(c.action_dim, m.action_dim); f(c.steps, m.steps); f(c.o, m.o); f(c.ag, m.ag); f(c.g, m.g);
  f(c.u, m.u); f(c.success, m.success); f(c.episode_return, m.episode_return);
}
template <class M, class F> void fields(tdaher_PolicyWeights& c, M& m, F&& f) {
  f(c.run, m.run); f(c.run_id, m.run_id); f(c.version, m.version); f(c.params, m.params);
}
template <class M, class F> void fields(tdaher_BatchRequest& c, M& m, F&& f) {
  f(c.run, m.run); f(c.run_id, m.run_id); f(c.credits, m.credits); f(c.request_seq, m.request_seq);
}
template <class M, class F> void fields(tdaher_Batch& c, M& m, F&& f) {
  f(c.run, m.run); f(c.run_id, m.run_id); f(c.kind, m.kind); f(c.request_seq, m.request_seq); f(c.size, m.size);
  f(c.obs_dim, m.obs_dim); f(c.goal_dim, m.goal_dim); f(c.action_dim, m.action_dim); f(c.o, m.o);
  f(c.g, m.g); f(c.u, m.u); f(c.o2, m.o2); f(c.r, m.r); f(c.epsilon, m.epsilon);
  f(c.episodes, m.episodes); f(c.successes, m.successes); f(c.augmented, m.augmented);
  f(c.resampled, m.resampled); f(c.rejected, m.rejected);
}
template <class M, class F> void fields(tdaher_NodeStatus& c, M& m, F&& f) {
  f(c.run, m.run); f(c.run_id, m.run_id); f(c.role, m.role); f(c.host, m.host); f(c.pid, m.pid); f(c.state, m.state);
  f(c.episodes_per_s, m.episodes_per_s); f(c.env_steps_per_s, m.env_steps_per_s);
  f(c.updates_per_s, m.updates_per_s); f(c.buffer_size, m.buffer_size); f(c.epsilon, m.epsilon);
  f(c.weight_version, m.weight_version); f(c.policy_lag, m.policy_lag); f(c.dropped, m.dropped);
  f(c.dropped_foreign, m.dropped_foreign); f(c.dropped_invalid, m.dropped_invalid);
  f(c.dropped_unexpected, m.dropped_unexpected);
  f(c.timestamp_ns, m.timestamp_ns); f(c.actor_id, m.actor_id); f(c.actor_workers, m.actor_workers);
  f(c.restarts, m.restarts); f(c.episodes, m.episodes); f(c.sim_warnings, m.sim_warnings);
}
template <class M, class F> void fields(tdaher_EvalResult& c, M& m, F&& f) {
  f(c.run, m.run); f(c.run_id, m.run_id); f(c.actor_id, m.actor_id); f(c.policy_version, m.policy_version);
  f(c.episodes, m.episodes); f(c.success_rate, m.success_rate); f(c.mean_return, m.mean_return);
}
template <class M, class F> void fields(tdaher_FlowControl& c, M& m, F&& f) {
  f(c.run, m.run); f(c.run_id, m.run_id); f(c.accept_episodes, m.accept_episodes); f(c.inserted, m.inserted); f(c.sampled, m.sampled);
}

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
template <> struct WireOf<Episode> { using type = tdaher_Episode; static const dds_topic_descriptor_t* desc() { return &tdaher_Episode_desc; } };
template <> struct WireOf<PolicyWeights> { using type = tdaher_PolicyWeights; static const dds_topic_descriptor_t* desc() { return &tdaher_PolicyWeights_desc; } };
template <> struct WireOf<BatchRequest> { using type = tdaher_BatchRequest; static const dds_topic_descriptor_t* desc() { return &tdaher_BatchRequest_desc; } };
template <> struct WireOf<Batch> { using type = tdaher_Batch; static const dds_topic_descriptor_t* desc() { return &tdaher_Batch_desc; } };
template <> struct WireOf<NodeStatus> { using type = tdaher_NodeStatus; static const dds_topic_descriptor_t* desc() { return &tdaher_NodeStatus_desc; } };
template <> struct WireOf<EvalResult> { using type = tdaher_EvalResult; static const dds_topic_descriptor_t* desc() { return &tdaher_EvalResult_desc; } };
template <> struct WireOf<FlowControl> { using type = tdaher_FlowControl; static const dds_topic_descriptor_t* desc() { return &tdaher_FlowControl_desc; } };

}  // namespace tdaher::dds::cyclone
