// Field lists pairing each fastddsgen-generated class (namespace ::tdaher) with our message
// struct (tdaher::dds). One list per type serves both directions: f(wire_field, our_field).
#pragma once

#include <type_traits>
#include <utility>

#include "tdaher/dds/dds.h"
#include "tdaher/idl/fastdds/tdaherPubSubTypes.h"

namespace tdaher::dds::fastdds {

// M is the message struct, const when writing.
template <class M, class F> void fields(::tdaher::Episode& w, M& m, F&& f) {
  f(w.run(), m.run); f(w.run_id(), m.run_id); f(w.actor_id(), m.actor_id); f(w.episode_seq(), m.episode_seq);
  f(w.policy_version(), m.policy_version); f(w.obs_dim(), m.obs_dim); f(w.goal_dim(), m.goal_dim);
  f(w.action_dim(), m.action_dim); f(w.steps(), m.steps); f(w.o(), m.o); f(w.ag(), m.ag);
  f(w.g(), m.g); f(w.u(), m.u); f(w.success(), m.success); f(w.episode_return(), m.episode_return);
}
template <class M, class F> void fields(::tdaher::PolicyWeights& w, M& m, F&& f) {
  f(w.run(), m.run); f(w.run_id(), m.run_id); f(w.version(), m.version); f(w.params(), m.params);
}
template <class M, class F> void fields(::tdaher::BatchRequest& w, M& m, F&& f) {
  f(w.run(), m.run); f(w.run_id(), m.run_id); f(w.credits(), m.credits); f(w.request_seq(), m.request_seq);
}
template <class M, class F> void fields(::tdaher::Batch& w, M& m, F&& f) {
  f(w.run(), m.run); f(w.run_id(), m.run_id); f(w.kind(), m.kind); f(w.request_seq(), m.request_seq); f(w.size(), m.size);
  f(w.obs_dim(), m.obs_dim); f(w.goal_dim(), m.goal_dim); f(w.action_dim(), m.action_dim);
  f(w.o(), m.o); f(w.g(), m.g); f(w.u(), m.u); f(w.o2(), m.o2); f(w.r(), m.r);
  f(w.epsilon(), m.epsilon); f(w.episodes(), m.episodes); f(w.successes(), m.successes);
  f(w.augmented(), m.augmented); f(w.resampled(), m.resampled); f(w.rejected(), m.rejected);
}
template <class M, class F> void fields(::tdaher::NodeStatus& w, M& m, F&& f) {
  f(w.run(), m.run); f(w.run_id(), m.run_id); f(w.role(), m.role); f(w.host(), m.host); f(w.pid(), m.pid);
  f(w.state(), m.state); f(w.episodes_per_s(), m.episodes_per_s);
  f(w.env_steps_per_s(), m.env_steps_per_s); f(w.updates_per_s(), m.updates_per_s);
  f(w.buffer_size(), m.buffer_size); f(w.epsilon(), m.epsilon);
  f(w.weight_version(), m.weight_version); f(w.policy_lag(), m.policy_lag);
  f(w.dropped(), m.dropped);
  f(w.dropped_foreign(), m.dropped_foreign); f(w.dropped_invalid(), m.dropped_invalid);
  f(w.dropped_unexpected(), m.dropped_unexpected); f(w.timestamp_ns(), m.timestamp_ns); f(w.actor_id(), m.actor_id);
  f(w.actor_workers(), m.actor_workers); f(w.restarts(), m.restarts); f(w.episodes(), m.episodes);
  f(w.sim_warnings(), m.sim_warnings);
}
template <class M, class F> void fields(::tdaher::EvalResult& w, M& m, F&& f) {
  f(w.run(), m.run); f(w.run_id(), m.run_id); f(w.actor_id(), m.actor_id); f(w.policy_version(), m.policy_version);
  f(w.episodes(), m.episodes); f(w.success_rate(), m.success_rate); f(w.mean_return(), m.mean_return);
}
template <class M, class F> void fields(::tdaher::FlowControl& w, M& m, F&& f) {
  f(w.run(), m.run); f(w.run_id(), m.run_id); f(w.accept_episodes(), m.accept_episodes); f(w.inserted(), m.inserted); f(w.sampled(), m.sampled);
}

// The IDL's enums are generated types of their own: converted by value.
template <class W, class M> void assign(W& w, const M& m) {
  if constexpr (std::is_enum_v<W>) w = static_cast<W>(m);
  else w = m;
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
template <> struct WireOf<Episode> { using type = ::tdaher::Episode; using pubsub = ::tdaher::EpisodePubSubType; };
template <> struct WireOf<PolicyWeights> { using type = ::tdaher::PolicyWeights; using pubsub = ::tdaher::PolicyWeightsPubSubType; };
template <> struct WireOf<BatchRequest> { using type = ::tdaher::BatchRequest; using pubsub = ::tdaher::BatchRequestPubSubType; };
template <> struct WireOf<Batch> { using type = ::tdaher::Batch; using pubsub = ::tdaher::BatchPubSubType; };
template <> struct WireOf<NodeStatus> { using type = ::tdaher::NodeStatus; using pubsub = ::tdaher::NodeStatusPubSubType; };
template <> struct WireOf<EvalResult> { using type = ::tdaher::EvalResult; using pubsub = ::tdaher::EvalResultPubSubType; };
template <> struct WireOf<FlowControl> { using type = ::tdaher::FlowControl; using pubsub = ::tdaher::FlowControlPubSubType; };

}  // namespace tdaher::dds::fastdds
