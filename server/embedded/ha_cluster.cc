#include "server/embedded/ha_cluster.h"

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "common/log.h"
#include "server/embedded/account.h"
#include "server/store/connection.h"

namespace navmark::server::embedded {
namespace fs = std::filesystem;
using common::Status;
using common::StatusOr;

namespace {

constexpr const char* kScope = "navmark";

// A free loopback TCP port (the kernel's pick; released at once, taken by etcd or Patroni when
// they start, which is close enough on a machine whose ports nobody else races for).
StatusOr<int> FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return common::Internal("cannot open a socket to find a free port");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  const bool ok = bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
                  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0;
  close(fd);
  if (!ok) return common::Internal("cannot bind a loopback socket to find a free port");
  return static_cast<int>(ntohs(a.sin_port));
}

bool PortAnswers(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return false;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<uint16_t>(port));
  const bool ok = connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  close(fd);
  return ok;
}

// The HTTP status of GET `path` on a loopback port (Patroni's REST API), 0 when it does not
// answer within a second.
int HttpStatus(int port, const std::string& path) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  timeval tv{1, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<uint16_t>(port));
  int status = 0;
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
    const std::string req =
        "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
    std::string reply;
    if (send(fd, req.data(), req.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(req.size())) {
      // To the end (Patroni closes): a reader that leaves early resets Patroni's write.
      char buf[4096];
      for (ssize_t n; (n = recv(fd, buf, sizeof buf, 0)) > 0 && reply.size() < (1 << 16);) {
        reply.append(buf, static_cast<size_t>(n));
      }
    }
    if (reply.size() >= 12) status = std::atoi(reply.c_str() + 9);  // "HTTP/1.0 200 OK"
  }
  close(fd);
  return status;
}

StatusOr<std::string> RandomHex(size_t bytes) {
  std::ifstream in("/dev/urandom", std::ios::binary);
  std::string raw(bytes, '\0');
  if (!in.read(raw.data(), static_cast<std::streamsize>(bytes))) {
    return common::Internal("cannot read /dev/urandom for the cluster's passwords");
  }
  static const char* kHex = "0123456789abcdef";
  std::string out;
  for (unsigned char c : raw) out += {kHex[c >> 4], kHex[c & 15]};
  return out;
}

pid_t ReadPid(const fs::path& file) {
  std::ifstream in(file);
  long pid = -1;
  if (!(in >> pid)) return -1;
  return static_cast<pid_t>(pid);
}

// Writes `text` to `path` through a temporary file and a rename: never half a file.
Status WriteFileAtomically(const fs::path& path, const std::string& text, fs::perms perms) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << text;
    if (!out) return common::Internal("cannot write " + tmp.string());
  }
  std::error_code ec;
  fs::permissions(tmp, perms, ec);
  fs::rename(tmp, path, ec);
  if (ec) return common::Internal("cannot rename " + tmp.string() + ": " + ec.message());
  return common::OkStatus();
}

std::string FindProgram(const std::vector<std::string>& candidates) {
  for (const auto& c : candidates) {
    if (access(c.c_str(), X_OK) == 0) return c;
  }
  return "";
}

void StopProcess(pid_t pid, double timeout_s) {
  if (!IsAlive(pid)) return;
  kill(pid, SIGTERM);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (IsAlive(pid) && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (IsAlive(pid)) {
    kill(pid, SIGKILL);
    while (IsAlive(pid)) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace

StatusOr<HaCluster> HaCluster::Locate(const HaClusterOptions& options) {
  HaCluster c;
  c.options_ = options;
  if (c.options_.pg_bin_dir.empty()) c.options_.pg_bin_dir = FindPgBinDir();
  if (c.options_.pg_bin_dir.empty() || !fs::exists(c.options_.pg_bin_dir + "/pg_ctl")) {
    return common::FailedPrecondition(
        "PostgreSQL server programs were not found under /usr/lib/postgresql: run "
        "scripts/setup.sh (postgresql-15, postgresql-15-postgis-3), or set NAVMARK_PG_BINDIR");
  }
  c.patroni_bin_ = FindProgram({"/usr/bin/patroni", "/usr/local/bin/patroni"});
  c.etcd_bin_ = FindProgram({"/usr/bin/etcd", "/usr/local/bin/etcd"});
  if (c.patroni_bin_.empty() || c.etcd_bin_.empty()) {
    return common::FailedPrecondition(
        std::string("a highly available cluster needs Patroni and etcd, and ") +
        (c.patroni_bin_.empty() ? "patroni" : "etcd") +
        " is not installed: run scripts/setup.sh (Debian's patroni and etcd-server)");
  }
  if (options.nodes < 2 || options.nodes > 9) {
    return common::InvalidArgument("a highly available cluster has 2 to 9 nodes, not " +
                                   std::to_string(options.nodes) +
                                   " (3: a primary and two standbys, one of them synchronous)");
  }
  NAVMARK_ASSIGN_OR_RETURN(auto place, PlaceForServerAccount(options.root));
  c.root_ = place.root;
  c.run_as_ = place.run_as;
  NAVMARK_RETURN_IF_ERROR(c.LoadOrMakeState());
  return c;
}

bool HaCluster::Exists() const { return fs::exists(root_ / "state"); }

fs::path HaCluster::node_dir(int node) const { return root_ / ("node" + std::to_string(node + 1)); }

fs::path HaCluster::SocketDir(int node) const { return SocketFolderFor(node_dir(node) / "run"); }

// The ports and passwords are chosen once, when the cluster is made, and kept in `state` and
// `secrets` (mode 600): a restart finds every node where the others expect it.
Status HaCluster::LoadOrMakeState() {
  std::map<std::string, std::string> kv;
  if (std::ifstream in(root_ / "state"); in) {
    std::string k, v;
    while (in >> k >> v) kv[k] = v;
    std::ifstream sec(root_ / "secrets");
    while (sec >> k >> v) kv[k] = v;
    nodes_ = std::atoi(kv["nodes"].c_str());
    etcd_client_port_ = std::atoi(kv["etcd_client_port"].c_str());
    etcd_peer_port_ = std::atoi(kv["etcd_peer_port"].c_str());
    for (int i = 0; i < nodes_; ++i) {
      pg_ports_.push_back(std::atoi(kv["pg_port_" + std::to_string(i + 1)].c_str()));
      rest_ports_.push_back(std::atoi(kv["rest_port_" + std::to_string(i + 1)].c_str()));
    }
    superuser_password_ = kv["superuser_password"];
    replication_password_ = kv["replication_password"];
    if (nodes_ < 2 || etcd_client_port_ <= 0 || superuser_password_.empty()) {
      return common::FailedPrecondition((root_ / "state").string() +
                                        " is damaged: remove the folder to make the cluster anew");
    }
    return common::OkStatus();
  }
  nodes_ = options_.nodes;
  NAVMARK_ASSIGN_OR_RETURN(etcd_client_port_, FreePort());
  NAVMARK_ASSIGN_OR_RETURN(etcd_peer_port_, FreePort());
  for (int i = 0; i < nodes_; ++i) {
    NAVMARK_ASSIGN_OR_RETURN(int pg, FreePort());
    NAVMARK_ASSIGN_OR_RETURN(int rest, FreePort());
    pg_ports_.push_back(pg);
    rest_ports_.push_back(rest);
  }
  NAVMARK_ASSIGN_OR_RETURN(superuser_password_, RandomHex(18));
  NAVMARK_ASSIGN_OR_RETURN(replication_password_, RandomHex(18));
  return common::OkStatus();
}

std::string HaCluster::NodeConnInfo(int node, const std::string& database) const {
  return "host=" + QuoteConnValue(SocketDir(node).string()) +
         " port=" + std::to_string(pg_ports_[node]) + " dbname=" + QuoteConnValue(database) +
         " user=navmark connect_timeout=2";
}

std::string HaCluster::ConnInfo() const {
  std::string hosts, ports;
  for (int i = 0; i < nodes_; ++i) {
    hosts += (i ? "," : "") + SocketDir(i).string();
    ports += (i ? "," : "") + std::to_string(pg_ports_[i]);
  }
  // connect_timeout bounds each host's try: a hung node (its postmaster stopped) is passed over
  // in 2 s instead of holding the connection attempt.
  return "host=" + QuoteConnValue(hosts) + " port=" + QuoteConnValue(ports) +
         " dbname=" + QuoteConnValue(options_.database) +
         " user=navmark target_session_attrs=read-write connect_timeout=2";
}

std::string HaCluster::StandbyConnInfo(int node) const {
  return NodeConnInfo(node, options_.database) + " target_session_attrs=standby";
}

// One patroni.yml per node. synchronous_mode: a commit returns only once a standby has it, so a
// failover (to that standby, the only one Patroni promotes) loses no acknowledged write.
// primary_start_timeout 0: a primary whose PostgreSQL died is replaced at once rather than
// restarted in place (which Patroni would otherwise try for 5 minutes). use_pg_rewind: the old
// primary rejoins as a standby without a full copy.
Status HaCluster::WriteNodeConfig(int node) const {
  const fs::path dir = node_dir(node);
  const std::string name = "node" + std::to_string(node + 1);
  const int etcd_port = node < static_cast<int>(etcd_port_for_node_.size())
                            ? etcd_port_for_node_[node]
                            : etcd_client_port_;
  std::ostringstream y;
  y << "scope: " << kScope << "\n"
    << "name: " << name << "\n"
    << "log:\n  level: "
    << (std::getenv("NAVMARK_PATRONI_LOG_LEVEL") ? std::getenv("NAVMARK_PATRONI_LOG_LEVEL")
                                                 : "WARNING")
    << "\n  dir: " << dir.string() << "\n"
    << "restapi:\n  listen: 127.0.0.1:" << rest_ports_[node]
    << "\n  connect_address: 127.0.0.1:" << rest_ports_[node]
    << "\n"
    // etcd's v2 protocol, not etcd3: Patroni 3.0's etcd3 leader update is an unconditional put
    // under a fresh lease, so a primary that wakes from a freeze, its lease expired, writes its
    // name over the new leader's key and takes the cluster back (and the new leader's writes
    // are rewound away: tests/e2e/failover_test.cc found it). The v2 update is a
    // compare-and-swap on the key's value, which the woken primary loses, and it demotes.
    << "etcd:\n  hosts: 127.0.0.1:" << etcd_port
    << "\n"
    // A route set by a test is a proxy: no discovery of etcd's own address behind it.
    << (etcd_port != etcd_client_port_ ? "  use_proxies: true\n" : "") << "bootstrap:\n  dcs:\n"
    << "    ttl: " << options_.ttl_s << "\n    loop_wait: " << options_.loop_wait_s
    << "\n    retry_timeout: " << options_.retry_timeout_s << "\n"
    << "    maximum_lag_on_failover: 1048576\n    primary_start_timeout: 0\n"
    << "    synchronous_mode: true\n"
    << "    postgresql:\n      use_pg_rewind: true\n      use_slots: true\n"
    << "      parameters:\n        wal_log_hints: 'on'\n        hot_standby: 'on'\n"
    << "        max_wal_senders: 10\n        max_replication_slots: 10\n"
    << "  initdb:\n  - encoding: UTF8\n  - locale: C\n"
    << "postgresql:\n"
    << "  listen: 127.0.0.1:" << pg_ports_[node] << "\n"
    << "  connect_address: 127.0.0.1:" << pg_ports_[node] << "\n"
    << "  data_dir: " << (dir / "data").string() << "\n"
    << "  bin_dir: " << options_.pg_bin_dir << "\n"
    << "  pgpass: " << (dir / "pgpass").string() << "\n"
    << "  use_unix_socket: true\n"
    // A standby's copy starts at once, not after a spread checkpoint (minutes).
    << "  basebackup:\n  - checkpoint: fast\n"
    << "  authentication:\n"
    << "    superuser:\n      username: navmark\n      password: " << superuser_password_ << "\n"
    << "    replication:\n      username: replicator\n      password: " << replication_password_
    << "\n"
    << "    rewind:\n      username: navmark\n      password: " << superuser_password_ << "\n"
    << "  parameters:\n"
    << "    unix_socket_directories: '" << SocketDir(node).string() << "'\n"
    << "    unix_socket_permissions: '0700'\n"
    << "    shared_buffers: 128MB\n    work_mem: 32MB\n    max_wal_size: 1GB\n"
    << "    log_min_messages: warning\n"
    << "  pg_hba:\n"
    << "  - local all all trust\n"
    << "  - host replication replicator 127.0.0.1/32 scram-sha-256\n"
    << "  - host all navmark 127.0.0.1/32 scram-sha-256\n";
  NAVMARK_RETURN_IF_ERROR(WriteFileAtomically(dir / "patroni.yml", y.str(),
                                              fs::perms::owner_read | fs::perms::owner_write));
  if (run_as_) NAVMARK_RETURN_IF_ERROR(ChownTree(dir, *run_as_));
  return common::OkStatus();
}

Status HaCluster::StartEtcd() {
  const fs::path dir = root_ / "etcd";
  if (IsAlive(ReadPid(dir / "etcd.pid"))) return common::OkStatus();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (run_as_) NAVMARK_RETURN_IF_ERROR(ChownTree(dir, *run_as_));
  const std::string client = "http://127.0.0.1:" + std::to_string(etcd_client_port_);
  const std::string peer = "http://127.0.0.1:" + std::to_string(etcd_peer_port_);
  NAVMARK_ASSIGN_OR_RETURN(
      pid_t pid,
      SpawnDaemon({etcd_bin_, "--name", "etcd1", "--data-dir", (dir / "data").string(),
                   "--listen-client-urls", client, "--advertise-client-urls", client,
                   "--listen-peer-urls", peer, "--initial-advertise-peer-urls", peer,
                   "--initial-cluster", "etcd1=" + peer, "--log-level", "warn", "--enable-v2=true"},
                  run_as_, dir.string(), (dir / "etcd.log").string(), options_.end_with_caller));
  NAVMARK_RETURN_IF_ERROR(
      WriteFileAtomically(dir / "etcd.pid", std::to_string(pid) + "\n", fs::perms::owner_all));
  for (int i = 0; i < 200 && !PortAnswers(etcd_client_port_); ++i) {
    if (!IsAlive(pid)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (!PortAnswers(etcd_client_port_)) {
    return common::Unavailable(
        "etcd did not start on 127.0.0.1:" + std::to_string(etcd_client_port_) + ": see " +
        (dir / "etcd.log").string());
  }
  return common::OkStatus();
}

Status HaCluster::StartNode(int node) {
  const fs::path dir = node_dir(node);
  if (IsAlive(ReadPid(dir / "patroni.pid"))) return common::OkStatus();
  std::error_code ec;
  fs::create_directories(dir, ec);
  fs::create_directories(SocketDir(node), ec);
  if (ec) return common::Internal("cannot create " + dir.string() + ": " + ec.message());
  fs::permissions(dir, fs::perms::owner_all, ec);
  if (run_as_) NAVMARK_RETURN_IF_ERROR(ChownTree(SocketDir(node), *run_as_));
  NAVMARK_RETURN_IF_ERROR(WriteNodeConfig(node));
  NAVMARK_ASSIGN_OR_RETURN(
      pid_t pid, SpawnDaemon({patroni_bin_, (dir / "patroni.yml").string()}, run_as_, dir.string(),
                             (dir / "patroni.out").string(), options_.end_with_caller));
  return WriteFileAtomically(dir / "patroni.pid", std::to_string(pid) + "\n", fs::perms::owner_all);
}

std::vector<HaMember> HaCluster::Members() const {
  std::vector<HaMember> out;
  for (int i = 0; i < nodes_; ++i) {
    HaMember m;
    m.name = "node" + std::to_string(i + 1);
    m.role = "down";
    m.patroni_pid = ReadPid(node_dir(i) / "patroni.pid");
    if (!IsAlive(m.patroni_pid)) m.patroni_pid = -1;
    m.postmaster_pid = ReadPid(node_dir(i) / "data" / "postmaster.pid");
    if (!IsAlive(m.postmaster_pid)) m.postmaster_pid = -1;
    if (m.postmaster_pid > 0) {
      auto conn = store::Connection::Open(NodeConnInfo(i, "postgres"));
      if (conn.ok()) {
        conn->set_reply_timeout(std::chrono::milliseconds(2000));
        auto r = conn->Query(
            "SELECT pg_is_in_recovery(), (SELECT timeline_id FROM pg_control_checkpoint())");
        if (r.ok()) {
          m.role = r->Text(0, 0) == "t" ? "standby" : "primary";
          m.timeline = static_cast<int>(r->Int(0, 1));
        }
      }
    }
    out.push_back(m);
  }
  return out;
}

std::optional<int> HaCluster::Primary() const {
  std::optional<int> found;
  const auto members = Members();
  for (int i = 0; i < static_cast<int>(members.size()); ++i) {
    if (members[i].role != "primary") continue;
    if (found) return std::nullopt;  // two: Patroni is demoting one; ask again
    found = i;
  }
  return found;
}

Status HaCluster::WaitForPrimary(int standbys, double timeout_s) const {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  std::string seen = "no node answered";
  while (std::chrono::steady_clock::now() < until) {
    if (auto p = Primary()) {
      auto conn = store::Connection::Open(NodeConnInfo(*p, "postgres"));
      if (conn.ok()) {
        auto r = conn->Query("SELECT count(*) FROM pg_stat_replication WHERE state = 'streaming'");
        // Settled also means that Patroni has named a synchronous standby (its REST /sync
        // answers 200 on that node): until then no standby may be promoted, and a primary that
        // dies is restarted in place.
        bool named = standbys == 0;
        for (int i = 0; i < nodes_ && !named; ++i) {
          named = i != *p && HttpStatus(rest_ports_[i], "/sync") == 200;
        }
        if (r.ok() && r->Int(0, 0) >= standbys && named) return common::OkStatus();
        if (r.ok()) {
          seen = "node" + std::to_string(*p + 1) + " is primary, " + std::string(r->Text(0, 0)) +
                 " of " + std::to_string(standbys) + " standbys stream from it" +
                 (named ? "" : ", none is named synchronous yet");
        }
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return common::Status(common::StatusCode::kDeadlineExceeded,
                        "the highly available cluster in " + root_.string() +
                            " did not settle within " + std::to_string(int(timeout_s)) + " s (" +
                            seen + "); last lines of the nodes' logs:\n" + LastLogLines());
}

std::string HaCluster::LastLogLines() const {
  std::string out;
  for (int i = 0; i < nodes_; ++i) {
    for (const char* f : {"patroni.log", "patroni.out"}) {
      std::ifstream in(node_dir(i) / f);
      std::vector<std::string> lines;
      for (std::string l; std::getline(in, l);) lines.push_back(l);
      for (size_t k = lines.size() > 5 ? lines.size() - 5 : 0; k < lines.size(); ++k) {
        out += "  node" + std::to_string(i + 1) + "/" + f + ": " + lines[k] + "\n";
      }
    }
  }
  return out;
}

Status HaCluster::Migrate(int primary, store::MigrationReport* report) const {
  NAVMARK_ASSIGN_OR_RETURN(auto admin, store::Connection::Open(NodeConnInfo(primary, "postgres")));
  NAVMARK_ASSIGN_OR_RETURN(auto exists, admin.Query("SELECT 1 FROM pg_database WHERE datname = $1",
                                                    {options_.database}));
  if (exists.rows() == 0) {
    NAVMARK_RETURN_IF_ERROR(admin.Execute("CREATE DATABASE \"" + options_.database + "\""));
  }
  NAVMARK_ASSIGN_OR_RETURN(auto conn, store::Connection::Open(ConnInfo()));
  NAVMARK_ASSIGN_OR_RETURN(auto rep, store::ApplyMigrations(conn, store::BuiltinMigrations()));
  if (report) *report = rep;
  return common::OkStatus();
}

Status HaCluster::Start(store::MigrationReport* report) {
  std::error_code ec;
  fs::create_directories(root_, ec);
  if (ec) return common::Internal("cannot create " + root_.string() + ": " + ec.message());
  fs::permissions(root_, fs::perms::owner_all, ec);
  if (!Exists()) {
    std::ostringstream state, secrets;
    state << "nodes " << nodes_ << "\netcd_client_port " << etcd_client_port_ << "\netcd_peer_port "
          << etcd_peer_port_ << "\n";
    for (int i = 0; i < nodes_; ++i) {
      state << "pg_port_" << i + 1 << " " << pg_ports_[i] << "\nrest_port_" << i + 1 << " "
            << rest_ports_[i] << "\n";
    }
    secrets << "superuser_password " << superuser_password_ << "\nreplication_password "
            << replication_password_ << "\n";
    NAVMARK_RETURN_IF_ERROR(WriteFileAtomically(root_ / "secrets", secrets.str(),
                                                fs::perms::owner_read | fs::perms::owner_write));
    NAVMARK_RETURN_IF_ERROR(WriteFileAtomically(root_ / "state", state.str(),
                                                fs::perms::owner_read | fs::perms::owner_write));
  }
  if (run_as_) NAVMARK_RETURN_IF_ERROR(ChownTree(root_, *run_as_));
  NAVMARK_RETURN_IF_ERROR(StartEtcd());
  for (int i = 0; i < nodes_; ++i) NAVMARK_RETURN_IF_ERROR(StartNode(i));
  NAVMARK_RETURN_IF_ERROR(WaitForPrimary(0, 120));
  auto primary = Primary();
  if (!primary) return common::Unavailable("no primary after start:\n" + LastLogLines());
  NAVMARK_RETURN_IF_ERROR(Migrate(*primary, report));
  NAVMARK_RETURN_IF_ERROR(WaitForPrimary(nodes_ - 1, 180));
  common::log::Info("db.ha_started", {{"root", root_.string()},
                                      {"nodes", std::to_string(nodes_)},
                                      {"primary", "node" + std::to_string(*primary + 1)}});
  return common::OkStatus();
}

Status HaCluster::Stop() {
  // Standbys first, so that stopping the primary last does not hand its role to one of them.
  const auto members = Members();
  std::vector<int> order;
  for (int i = 0; i < nodes_; ++i) {
    if (members[i].role != "primary") order.push_back(i);
  }
  for (int i = 0; i < nodes_; ++i) {
    if (members[i].role == "primary") order.push_back(i);
  }
  for (int i : order) {
    // Patroni stops its PostgreSQL on SIGTERM (a fast shutdown) before it exits.
    StopProcess(ReadPid(node_dir(i) / "patroni.pid"), 60);
    const pid_t pm = ReadPid(node_dir(i) / "data" / "postmaster.pid");
    if (IsAlive(pm)) {
      NAVMARK_ASSIGN_OR_RETURN(
          auto r, RunProcess({options_.pg_bin_dir + "/pg_ctl", "stop", "-w", "-m", "fast", "-D",
                              (node_dir(i) / "data").string()},
                             run_as_, root_.string()));
      if (r.exit_code != 0) {
        return common::Internal(
            "node" + std::to_string(i + 1) +
            "'s PostgreSQL outlived its Patroni and pg_ctl could not stop it: " + r.output);
      }
    }
  }
  StopProcess(ReadPid(root_ / "etcd" / "etcd.pid"), 30);
  return common::OkStatus();
}

}  // namespace navmark::server::embedded
