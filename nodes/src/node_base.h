// What every node's loop starts from: its options and config, the task, the schedule's numbers
// and its DDS participant (private to nodes/).
#pragma once

#include "tdaher/experiment/builders.h"
#include "tdaher/experiment/schedule.h"
#include "tdaher/nodes/common.h"

namespace tdaher::nodes {

struct NodeBase {
  explicit NodeBase(const NodeOptions& options)
      : o_(options),
        c_(options.config),
        task_(experiment::require_task(c_.task)),
        sched_(experiment::node_schedule(c_)),
        participant_(participant_options(c_, o_.run)) {}

  // The eval rounds the replay and the learner collect: lockstep runs train.n_actors workers,
  // async ones the actors the run was started with.
  EvalRounds eval_rounds() const {
    return EvalRounds(sched_.versions_per_eval, sched_.lockstep ? sched_.actors : o_.expected_actors);
  }

  const NodeOptions& o_;
  const config::RunConfig& c_;
  const envs::TaskSpec& task_;
  const experiment::NodeSchedule sched_;
  dds::Participant participant_;
};

}  // namespace tdaher::nodes
