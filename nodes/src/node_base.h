// What every node's loop starts from: its options and config, the task, the schedule's numbers
// and its DDS participant (private to nodes/).
#pragma once

#include <cstdio>
#include <map>
#include <string>

#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/schedule.h"
#include "tdaher/experiment/eval_rounds.h"
#include "tdaher/nodes/common.h"
#include "tdaher/nodes/heartbeat.h"
#include "tdaher/nodes/participant.h"
#include "tdaher/nodes/run_id.h"
#include "tdaher/nodes/wire_checks.h"

namespace tdaher::nodes {

using experiment::eval_actors;
using experiment::EvalRounds;

struct NodeBase {
  NodeBase(const NodeOptions& options, const char* role)
      : role_(role),
        o_(options),
        c_(options.config),
        task_(experiment::require_task(c_.task)),
        sched_(experiment::node_schedule(c_)),
        run_id_(options.run_id != 0 ? options.run_id : default_run_id(options.run)),
        participant_(participant_options(c_, o_.run, options.identity.empty() ? role : options.identity)) {}

  // A message of this run instance; any other is counted in drops.foreign (and the first few of
  // each kind, `what`, are logged). Called from one thread of the node.
  template <class M> bool ours(const M& m, Drops& drops, const char* what) {
    if (m.run == o_.run && m.run_id == run_id_) return true;
    ++drops.foreign;
    if (++foreign_logged_[what] <= 3 && o_.verbose) {
      std::fprintf(stderr, "%s: dropped %s of another run instance (run %s, run id %s; ours: %s)\n", role_, what,
                   m.run.c_str(), run_id_text(m.run_id).c_str(), run_id_text(run_id_).c_str());
    }
    return false;
  }
  // Stamps an outgoing message with the run and its instance.
  template <class M> M& stamp(M& m) const {
    m.run = o_.run;
    m.run_id = run_id_;
    return m;
  }

  // The eval rounds the replay and the learner collect: each closes when its actors reported
  // (eval_actors: train.n_actors workers, or in async runs with fewer actors all of them).
  EvalRounds eval_rounds() const { return EvalRounds(sched_, eval_actors(sched_, o_.expected_actors)); }

  const char* const role_;  // "actor", "replay" or "learner"
  const NodeOptions& o_;
  const config::RunConfig& c_;
  const envs::TaskSpec& task_;
  const experiment::NodeSchedule sched_;
  const std::uint64_t run_id_;
  dds::Participant participant_;
  std::map<std::string, int> foreign_logged_;
};

}  // namespace tdaher::nodes
