// Who a node is on the wire: its DDS participant (domain, profile, security identity) and whether
// its config may take the run off the host.
#pragma once

#include <string>

#include "tdaher/config/config.h"
#include "tdaher/dds/dds.h"

namespace tdaher::nodes {

// "actor-ID": the DDS Security identity of the actor process whose first worker is ID (the
// others are "replay", "learner" and "monitor", the role names).
std::string actor_identity(int first_id);

// The participant of a node of `run`. With dds.security.enabled, it proves `identity`
// (dds.security.dir/IDENTITY.pem and .key, from `tdaher security init`); throws
// std::invalid_argument naming a missing file.
dds::ParticipantOptions participant_options(const config::RunConfig& config, const std::string& run,
                                            const std::string& identity = "");

// Why this config may not start a node: dds.peers or a non-loopback dds.interfaces without
// dds.security or dds.insecure (a multi-host run without DDS Security is open to anyone who
// reaches its hosts, docs/security.md); empty when it may. A custom dds.profile is the user's.
std::string network_exposure_problem(const config::RunConfig& config);

}  // namespace tdaher::nodes
