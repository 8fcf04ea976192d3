#include "support/test_files.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <thread>
#include <vector>

namespace navmark::testing {

cv::Mat MakeTexture(int width, int height, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat acc(height, width, CV_32F, cv::Scalar(0));
  for (double sigma : {1.5, 4.0, 12.0}) {
    cv::Mat noise(height, width, CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), sigma);
    cv::normalize(noise, noise, -1.0, 1.0, cv::NORM_MINMAX);
    acc += noise * 40.0;
  }
  acc += 128.0;
  cv::Mat img;
  acc.convertTo(img, CV_8U);
  const int shapes = width * height / 4000;
  for (int i = 0; i < shapes; ++i) {
    cv::Point c(rng.uniform(0, width), rng.uniform(0, height));
    const int r = rng.uniform(3, 18);
    const int v = rng.uniform(0, 256);
    if (rng.uniform(0, 2)) {
      cv::circle(img, c, r, cv::Scalar(v), cv::FILLED, cv::LINE_AA);
    } else {
      cv::rectangle(img, c, c + cv::Point(r, rng.uniform(3, 18)), cv::Scalar(v), cv::FILLED);
    }
  }
  return img;
}

TempDir::TempDir() {
  char tmpl[] = "/tmp/navmark-test-data-XXXXXX";
  dir_ = mkdtemp(tmpl) ? tmpl : "/tmp";
}

TempDir::~TempDir() {
  std::error_code ec;
  if (dir_ != "/tmp") std::filesystem::remove_all(dir_, ec);
}

void LetTheClusterAccountEnter(const std::string& dir) {
  namespace fs = std::filesystem;
  fs::permissions(dir, fs::perms::owner_all | fs::perms::group_exec | fs::perms::others_exec);
}

namespace fs = std::filesystem;

std::vector<pid_t> ClusterProcesses(const std::string& data_dir_text) {
  const fs::path data_dir(data_dir_text);
  std::ifstream pidfile(data_dir / "postmaster.pid");
  pid_t postmaster = 0;
  if (!(pidfile >> postmaster) || postmaster <= 0) return {};
  std::vector<pid_t> out = {postmaster};
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(e.path() / "stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    // pid (comm) state ppid ...: comm may hold spaces, so read after the last ')'.
    std::istringstream rest(line.substr(line.rfind(')') + 1));
    char state;
    pid_t ppid = 0;
    if (rest >> state >> ppid && ppid == postmaster) out.push_back(std::stoi(name));
  }
  return out;
}

void KillCluster(const std::string& data_dir) {
  const auto procs = ClusterProcesses(data_dir);
  for (pid_t p : procs) kill(p, SIGKILL);
  for (int i = 0; i < 500; ++i) {
    bool alive = false;
    for (pid_t p : procs) alive |= kill(p, 0) == 0;
    if (!alive) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

int FreePort() {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  close(s);
  return ntohs(a.sin_port);
}

pid_t SpawnProcess(const std::vector<std::string>& argv, const std::string& stderr_path) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!stderr_path.empty()) {
    posix_spawn_file_actions_addopen(&actions, 2, stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
  }
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    std::fprintf(stderr, "cannot start %s: %s\n", args[0], std::strerror(rc));
    return -1;
  }
  return pid;
}

}  // namespace navmark::testing
