// navmark corrections apply|list|undo, navmark navrank recompute: the operator's maintenance of
// the store through navmark-server (MaintenanceService, operator token), so that every change
// is recorded, undoable and seen by aircraft as new tile etags.
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "cli/commands.h"
#include "cli/link.h"
#include "navmark/v1/maintenance.grpc.pb.h"

namespace navmark::cli {
namespace {

struct ServerFlags {
  std::string server = "127.0.0.1:50051", token_file, tls_ca;
  int timeout_s = 120;
};

void AddServerFlags(CLI::App* cmd, ServerFlags& f) {
  cmd->add_option("--server", f.server, kServerHelp)->capture_default_str();
  cmd->add_option("--token-file", f.token_file, "file holding an operator token")->required();
  cmd->add_option("--tls-ca", f.tls_ca, "PEM of the CA that signed the server's certificate (TLS)");
  cmd->add_option("--timeout", f.timeout_s, "seconds to wait for the server")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

// A stub and a context carrying the token and the deadline, or the reason there is none.
struct Call {
  std::unique_ptr<v1::MaintenanceService::Stub> stub;
  grpc::ClientContext ctx;
};

common::Status Connect(const ServerFlags& f, Call* call) {
  NAVMARK_ASSIGN_OR_RETURN(const std::string token, ReadToken(f.token_file));
  NAVMARK_ASSIGN_OR_RETURN(auto creds, ChannelCredentials(f.tls_ca));
  NAVMARK_ASSIGN_OR_RETURN(auto channel, ServerChannel(f.server, creds));
  call->stub = v1::MaintenanceService::NewStub(channel);
  call->ctx.AddMetadata("authorization", "Bearer " + token);
  call->ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(f.timeout_s));
  return common::OkStatus();
}

common::Status FailRpc(const grpc::Status& s, const ServerFlags& f) {
  std::string hint;
  if (s.error_code() == grpc::StatusCode::UNAVAILABLE)
    hint = " (is navmark-server running at " + f.server + "?)";
  if (s.error_code() == grpc::StatusCode::PERMISSION_DENIED ||
      s.error_code() == grpc::StatusCode::UNAUTHENTICATED)
    hint = " (corrections and NavRank need an operator token)";
  return Failure(s.error_message() + hint);
}

void PrintCorrection(const v1::Correction& c) {
  std::printf("%4u  %-20s  %-20s  %6s  %+9.3f %+9.3f %+9.3f  %9llu  %s  [%.6f,%.6f,%.6f,%.6f]\n",
              c.id(), c.applied_at().c_str(),
              c.undone_at().empty() ? "in force" : c.undone_at().c_str(),
              c.source_id() ? std::to_string(c.source_id()).c_str() : "all", c.bias_north_m(),
              c.bias_east_m(), c.bias_down_m(),
              static_cast<unsigned long long>(c.landmarks_moved()), c.origin().c_str(),
              c.region().west(), c.region().south(), c.region().east(), c.region().north());
}

void PrintHeader() {
  std::printf("%4s  %-20s  %-20s  %6s  %9s %9s %9s  %9s  %s\n", "id", "applied", "undone", "source",
              "north m", "east m", "down m", "landmarks", "origin  [region W,S,E,N]");
}

bool ParseTriple(const std::string& text, double* a, double* b, double* c) {
  char c1, c2, rest;
  return std::sscanf(text.c_str(), "%lf %c %lf %c %lf %c", a, &c1, b, &c2, c, &rest) == 5 &&
         c1 == ',' && c2 == ',' && std::isfinite(*a + *b + *c);
}

// corrections apply: the bias parsed, the landmarks named (a source, a region or both), one call.
common::Status ApplyCorrection(const std::string& bias, const std::string& region, uint32_t source,
                               const std::string& origin, const ServerFlags& af) {
  v1::ApplyCorrectionRequest req;
  double n, e, d;
  if (!ParseTriple(bias, &n, &e, &d))
    return Failure("--bias must be north,east,down in metres (got '" + bias + "')");
  req.set_bias_north_m(n), req.set_bias_east_m(e), req.set_bias_down_m(d);
  if (!region.empty()) {
    double w, s, ea, no;
    char c1, c2, c3;
    if (std::sscanf(region.c_str(), "%lf %c %lf %c %lf %c %lf", &w, &c1, &s, &c2, &ea, &c3, &no) !=
        7) {
      return Failure("--region must be west,south,east,north in degrees");
    }
    auto* r = req.mutable_region();
    r->set_west(w), r->set_south(s), r->set_east(ea), r->set_north(no);
  }
  if (region.empty() && source == 0)
    return Failure("say which landmarks to move: --source ID, --region W,S,E,N, or both");
  req.set_source_id(source);
  req.set_origin(origin);
  Call call;
  if (auto s = Connect(af, &call); !s.ok()) return s;
  v1::Correction c;
  const grpc::Status st = call.stub->ApplyCorrection(&call.ctx, req, &c);
  if (!st.ok()) return FailRpc(st, af);
  std::printf("applied correction %u: moved %llu landmarks by -(%+.3f, %+.3f, %+.3f) m NED\n",
              c.id(), static_cast<unsigned long long>(c.landmarks_moved()), n, e, d);
  std::printf("  undo with: navmark corrections undo %u --token-file ...\n", c.id());
  return common::OkStatus();
}

// corrections list: a page at a time, each its own call, until the server says there is no more.
common::Status ListCorrections(const ServerFlags& lf) {
  v1::ListCorrectionsRequest req;
  bool any = false;
  do {
    Call call;
    if (auto s = Connect(lf, &call); !s.ok()) return s;
    v1::ListCorrectionsResponse resp;
    const grpc::Status st = call.stub->ListCorrections(&call.ctx, req, &resp);
    if (!st.ok()) return FailRpc(st, lf);
    for (const auto& c : resp.corrections()) {
      if (!any) PrintHeader();
      any = true;
      PrintCorrection(c);
    }
    req.set_page_token(resp.next_page_token());
  } while (!req.page_token().empty());
  if (!any) std::printf("no corrections\n");
  return common::OkStatus();
}

// corrections undo ID.
common::Status UndoCorrection(uint32_t undo_id, const ServerFlags& uf) {
  Call call;
  if (auto s = Connect(uf, &call); !s.ok()) return s;
  v1::UndoCorrectionRequest req;
  req.set_id(undo_id);
  v1::Correction c;
  const grpc::Status st = call.stub->UndoCorrection(&call.ctx, req, &c);
  if (!st.ok()) return FailRpc(st, uf);
  std::printf("undid correction %u: %llu landmarks back where they were\n", c.id(),
              static_cast<unsigned long long>(c.landmarks_moved()));
  return common::OkStatus();
}

void RegisterCorrections(CLI::App& app, Action& action) {
  CLI::App* cmd = app.add_subcommand(
      "corrections", "apply, list and undo position corrections of the store (operator)");
  cmd->require_subcommand(1);
  cmd->footer(
      "A correction (dissertation §3.6.1) subtracts a NED bias (stored minus true position,\n"
      "e.g. from `navmark calibrate`) from the landmarks of one reference source, of a region,\n"
      "or of a source within a region, in one transaction. Each moved landmark's position is\n"
      "recorded, so undo restores it bit for bit; corrections come off in the reverse order.\n"
      "The moved landmarks' tiles get new etags, so aircraft refetch them.\n\n"
      "Examples:\n"
      "  navmark corrections apply --source 3 --bias 6.1,-8.0,4.9 --origin 'calibration flight "
      "cal-1' --token-file operator.token\n"
      "  navmark corrections list --token-file operator.token\n"
      "  navmark corrections undo 7 --token-file operator.token");

  static ServerFlags af, lf, uf;
  static std::string bias, region, origin;
  static uint32_t source = 0, undo_id = 0;
  CLI::App* apply =
      cmd->add_subcommand("apply", "subtract a bias from a source's or region's landmarks");
  apply->add_option("--bias", bias, "north,east,down metres: stored minus true position")
      ->required();
  apply->add_option("--source", source, "reference source id (`navmark db summary` lists them)");
  apply->add_option("--region", region, "west,south,east,north degrees");
  apply->add_option("--origin", origin, "where the estimate comes from, e.g. a flight")->required();
  AddServerFlags(apply, af);
  apply->callback(
      [&] { action = Command([&] { return ApplyCorrection(bias, region, source, origin, af); }); });

  CLI::App* list = cmd->add_subcommand("list", "every correction, in force or undone");
  AddServerFlags(list, lf);
  list->callback([&] { action = Command([&] { return ListCorrections(lf); }); });

  CLI::App* undo = cmd->add_subcommand("undo", "put a correction's landmarks back where they were");
  undo->add_option("id", undo_id, "correction id (`corrections list`)")->required();
  AddServerFlags(undo, uf);
  undo->callback([&] { action = Command([&] { return UndoCorrection(undo_id, uf); }); });
}

void RegisterNavRank(CLI::App& app, Action& action) {
  CLI::App* cmd = app.add_subcommand("navrank", "recompute NavRank in the store (operator)");
  cmd->require_subcommand(1);
  static ServerFlags f;
  static bool all = false;
  CLI::App* re = cmd->add_subcommand(
      "recompute", "NavRank (eq. 80) from the uploaded inlier and outlier counts");
  re->footer(
      "Uploads recompute NavRank of the landmarks they touch; this recomputes it on demand:\n"
      "the landmarks whose counts changed since the last recompute, or --all (e.g. after\n"
      "changing the thresholds of the server).\n\n"
      "Example:\n"
      "  navmark navrank recompute --all --token-file operator.token");
  re->add_flag("--all", all, "every landmark, not only those whose counts changed");
  AddServerFlags(re, f);
  re->callback([&] {
    action = Command([&]() -> common::Status {
      Call call;
      if (auto s = Connect(f, &call); !s.ok()) return s;
      v1::RecomputeNavRankRequest req;
      req.set_scope(all ? v1::RecomputeNavRankRequest::SCOPE_ALL
                        : v1::RecomputeNavRankRequest::SCOPE_TOUCHED);
      v1::RecomputeNavRankResponse resp;
      const grpc::Status st = call.stub->RecomputeNavRank(&call.ctx, req, &resp);
      if (!st.ok()) return FailRpc(st, f);
      std::printf("NavRank recomputed: %llu landmarks changed rank\n",
                  static_cast<unsigned long long>(resp.landmarks_updated()));
      return common::OkStatus();
    });
  });
}

}  // namespace

void RegisterMaintenance(CLI::App& app, GlobalFlags&, Action& action) {
  RegisterCorrections(app, action);
  RegisterNavRank(app, action);
}

}  // namespace navmark::cli
