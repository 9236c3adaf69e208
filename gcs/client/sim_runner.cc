#include "gcs/client/sim_runner.h"

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include "common/auth/key_files.h"
#include "common/dds/names.h"
#include "gcs/client/interrupt.h"

namespace kestrel::gcs {
namespace fs = std::filesystem;

std::optional<std::string> SimOptions::validate() const {
  if (auto e = dds::vehicle_name_error(vehicle)) return *e;
  if (!scenario.empty() && !fs::is_regular_file(scenario))
    return "scenario file '" + scenario + "' does not exist";
  if (!(start_timeout_s > 0)) return "start timeout must be > 0 s";
  if (!(stop_grace_s > 0)) return "stop grace must be > 0 s";
  if (sim_nice < 0 || sim_nice > 19) return "simulator niceness must be in [0, 19]";
  return std::nullopt;
}

SimRunner::SimRunner(SimOptions options) : opt_(std::move(options)) {
  if (auto e = opt_.validate()) throw std::invalid_argument(*e);
  if (opt_.bin_dir.empty()) opt_.bin_dir = executable_dir();
  std::string tmpl = "/tmp/kestrel-" + opt_.vehicle + "-XXXXXX";
  if (mkdtemp(tmpl.data()) == nullptr)
    throw std::runtime_error("cannot create a run folder " + tmpl);
  run_dir_ = tmpl;
  pty_link_ = run_dir_ + "/n1";
  authorized_keys_path_ = run_dir_ + "/authorized_keys";
  if (opt_.lockstep)
    lockstep_path_ =
        "/dev/shm/kestrel-" + opt_.vehicle + "-" + std::to_string(getpid()) + ".lockstep";
}

SimRunner::~SimRunner() { stop(); }

std::string SimRunner::log_path(const std::string& name) const {
  return opt_.log_to_files ? run_dir_ + "/" + name + ".log" : "";
}

std::vector<std::string> SimRunner::sim_command() const {
  std::vector<std::string> cmd = {opt_.bin_dir + "/kestrel-sim", "--pty-link", pty_link_,
                                  "--vehicle", opt_.vehicle};
  if (!opt_.scenario.empty()) cmd.insert(cmd.end(), {"--scenario", opt_.scenario});
  if (opt_.seed) cmd.insert(cmd.end(), {"--seed", std::to_string(*opt_.seed)});
  if (opt_.lockstep) cmd.insert(cmd.end(), {"--lockstep", lockstep_path_});
  if (opt_.lockstep && opt_.lockstep_max_speed > 0) {
    cmd.insert(cmd.end(), {"--lockstep-max-speed", std::to_string(opt_.lockstep_max_speed)});
  }
  if (opt_.sim_nice > 0) cmd.insert(cmd.end(), {"--nice", std::to_string(opt_.sim_nice)});
  cmd.insert(cmd.end(), opt_.sim_args.begin(), opt_.sim_args.end());
  return cmd;
}

std::vector<std::string> SimRunner::daemon_command() const {
  std::vector<std::string> cmd = {opt_.bin_dir + "/kestreld", "--n1-port", pty_link_, "--vehicle",
                                  opt_.vehicle};
  if (opt_.lockstep) cmd.insert(cmd.end(), {"--lockstep", lockstep_path_});
  cmd.insert(cmd.end(), {"--authorized-keys", authorized_keys_path_});
  if (opt_.allow_goal_pose) cmd.push_back("--allow-goal-pose");
  cmd.insert(cmd.end(), opt_.daemon_args.begin(), opt_.daemon_args.end());
  return cmd;
}

void SimRunner::start() {
  std::vector<auth::AuthorizedKey> keys;
  if (opt_.pair_local_key) {
    const auth::Identity id = auth::load_or_generate_identity(auth::default_key_path(), auth::default_comment());
    keys.push_back({id.key.public_key(), id.comment, 0});
    paired_key_ = auth::fingerprint(id.key.public_key());
  }
  auth::save_authorized_keys(authorized_keys_path_, keys);
  sim_ = std::make_unique<ChildProcess>("kestrel-sim", sim_command(), log_path("kestrel-sim"));
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(opt_.start_timeout_s);
  for (;;) {
    std::error_code ec;
    const bool link_ready = fs::exists(pty_link_, ec);  // follows the symlink: the pty exists
    const bool lockstep_ready = !opt_.lockstep || fs::exists(lockstep_path_, ec);
    if (link_ready && lockstep_ready) break;
    if (!sim_->running()) {
      throw std::runtime_error("kestrel-sim " + sim_->exit_description() +
                               " before creating its pty link " + pty_link_ +
                               (opt_.log_to_files ? "; log: " + log_path("kestrel-sim") : ""));
    }
    if (interrupted()) throw std::runtime_error("interrupted while starting kestrel-sim");
    if (std::chrono::steady_clock::now() > deadline) {
      throw std::runtime_error("kestrel-sim did not create " +
                               (link_ready ? lockstep_path_ : pty_link_) + " within " +
                               std::to_string(opt_.start_timeout_s) + " s");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  daemon_ = std::make_unique<ChildProcess>("kestreld", daemon_command(), log_path("kestreld"));
}

pid_t SimRunner::daemon_pid() const { return daemon_ ? daemon_->pid() : 0; }
pid_t SimRunner::sim_pid() const { return sim_ ? sim_->pid() : 0; }

void SimRunner::restart_daemon() {
  if (daemon_ && daemon_->running()) throw std::runtime_error("kestreld is still running");
  ++daemon_restarts_;
  daemon_ = std::make_unique<ChildProcess>("kestreld", daemon_command(),
                                           log_path("kestreld-" + std::to_string(daemon_restarts_)));
}

std::optional<std::string> SimRunner::check() {
  for (ChildProcess* c : {sim_.get(), daemon_.get()}) {
    if (c != nullptr && !c->running()) {
      std::string why = c->name() + " " + c->exit_description();
      if (opt_.log_to_files) why += "; log: " + log_path(c->name());
      return why;
    }
  }
  return std::nullopt;
}

std::vector<std::string> SimRunner::stop() {
  std::vector<std::string> notes;
  const auto grace_ns = static_cast<std::int64_t>(opt_.stop_grace_s * 1e9);
  // The daemon first (it may release control authority), then the vehicle.
  for (std::unique_ptr<ChildProcess>* c : {&daemon_, &sim_}) {
    if (!*c) continue;
    const bool was_running = (*c)->running();
    const bool graceful = (*c)->stop(grace_ns);
    // Stopping within the grace after our SIGINT is a clean stop, whatever its status.
    if (!was_running || !graceful) notes.push_back((*c)->name() + " " + (*c)->exit_description());
    c->reset();
  }
  std::error_code ec;
  fs::remove(pty_link_, ec);
  fs::remove(authorized_keys_path_, ec);
  if (!lockstep_path_.empty()) fs::remove(lockstep_path_, ec);
  fs::remove(run_dir_, ec);  // only if empty (no logs kept)
  return notes;
}

}  // namespace kestrel::gcs
