#include "tdaher/nodes/participant.h"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "tdaher/experiment/builders.h"
#include "tdaher/learner/policy.h"

namespace tdaher::nodes {

std::string actor_identity(int first_id) { return "actor-" + std::to_string(first_id); }

dds::ParticipantOptions participant_options(const config::RunConfig& c, const std::string& run,
                                            const std::string& identity) {
  dds::ParticipantOptions o;
  if (c.dds.security.enabled) {
    if (c.dds.security.dir.empty()) {
      throw std::invalid_argument("dds.security.enabled needs dds.security.dir: the folder of `tdaher security init`");
    }
    if (identity.empty()) throw std::invalid_argument("dds.security: this participant has no identity");
    const std::filesystem::path dir = std::filesystem::absolute(c.dds.security.dir);
    const auto file = [&](const std::string& name) {
      const std::filesystem::path p = dir / name;
      if (!std::filesystem::exists(p)) {
        throw std::invalid_argument("dds.security: no " + p.string() + " (`tdaher security init --run " + run +
                                    " --out " + c.dds.security.dir + " --actors N` makes one per actor)");
      }
      return p.string();
    };
    o.security = {file("ca.pem"), file(identity + ".pem"), file(identity + ".key"), file("governance.p7s"),
                  file("permissions.p7s")};
    // The vendors only say "topic not found in allow rule" for files of another run: say which.
    std::ifstream granted(file("permissions.xml"));
    const std::string text((std::istreambuf_iterator<char>(granted)), std::istreambuf_iterator<char>());
    if (text.find("<topic>" + dds::topic_name<dds::NodeStatus>(run) + "</topic>") == std::string::npos) {
      throw std::invalid_argument("dds.security: the files in " + dir.string() + " are not for run '" + run +
                                  "' (its permissions.xml grants no topic of it): make them with `tdaher security init "
                                  "--run " +
                                  run + " --out DIR`, or give --run the name they were made for");
    }
  }
  o.vendor = dds::parse_vendor(c.dds.vendor);
  o.domain_id = c.dds.domain_id;
  o.run = run;
  o.profile = c.dds.profile;
  o.peers = c.dds.peers;
  o.interfaces = c.dds.interfaces;
  o.udp_only = c.dds.transport == "udp";
  o.max_message_size = static_cast<std::uint32_t>(c.dds.max_message_size);
  // Every weights sample of the run has this size: Fast DDS may then share it on one host.
  o.policy_weights_floats = static_cast<std::uint32_t>(learner::Policy::num_parameters(experiment::ddpg_config(c)));
  return o;
}

std::string network_exposure_problem(const config::RunConfig& c) {
  std::string off_host;
  for (const auto& p : c.dds.peers) off_host += (off_host.empty() ? "dds.peers " : ", ") + p;
  for (const auto& a : c.dds.interfaces) {
    if (a.rfind("127.", 0) != 0) off_host += (off_host.empty() ? "dds.interfaces " : ", ") + a;
  }
  if (off_host.empty() || c.dds.insecure || c.dds.security.enabled) return "";
  return off_host +
         " take this run off the host without DDS Security: anyone who reaches these addresses can "
         "read the run and write to it. Turn on dds.security (tdaher security init), or, on a network you control, "
         "set dds.insecure: true (docs/security.md)";
}

}  // namespace tdaher::nodes
