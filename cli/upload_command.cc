// navmark upload JOURNAL --server HOST:PORT --token-file FILE
#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

#include "cli/commands.h"
#include "cli/link.h"
#include "client/recorder/upload.h"
#include "common/progress.h"

namespace navmark::cli {

void RegisterUpload(CLI::App& app, GlobalFlags&, Action& action) {
  static std::string journal, server = "127.0.0.1:50051", token_file, tls_ca, flight_id;
  static int batch = 5000;
  static bool quiet = false;
  CLI::App* cmd =
      app.add_subcommand("upload", "after landing: send the flight recorder to the server");
  cmd->footer(
      "Reads the flight journal `navmark locate` wrote and sends, for every landmark, how often\n"
      "it was queried, matched as an inlier and rejected as an outlier (dissertation eq.\n"
      "75-79), in numbered batches the server applies exactly once. The server recomputes\n"
      "NavRank (eq. 80) for what each batch touched. An upload cut short is resumed by running\n"
      "the same command again: batches already acknowledged are not sent twice.\n\n"
      "Examples:\n"
      "  navmark upload runs/pass-3dof/flight.journal --token-file aircraft.token");
  cmd->add_option("journal", journal, "flight journal (flight.journal in a run folder)")
      ->required();
  cmd->add_option("--server", server, kServerHelp)->capture_default_str();
  cmd->add_option("--token-file", token_file, "file holding an aircraft (or operator) token")
      ->required();
  cmd->add_option("--tls-ca", tls_ca, "PEM of the CA that signed the server's certificate (TLS)");
  cmd->add_option("--flight-id", flight_id,
                  "flight id on the server (default: the flight's name and a hash of the journal)");
  cmd->add_option("--batch", batch, "landmarks per batch")->capture_default_str();
  static double retry_seconds = client::recorder::UploadOptions{}.retry_seconds;
  cmd->add_option("--retry-seconds", retry_seconds,
                  "how long one batch is retried while the server or its database is unreachable "
                  "(a failover of the primary takes seconds); 0: one attempt")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
  cmd->add_flag("-q,--quiet", quiet, "no progress bar");
  cmd->callback([&] {
    action = Command([&]() -> common::Status {
      auto token = ReadToken(token_file);
      if (!token.ok()) return token.status();
      auto creds = ChannelCredentials(tls_ca);
      if (!creds.ok()) return creds.status();
      auto channel = ServerChannel(server, *creds);
      if (!channel.ok()) return channel.status();
      client::recorder::UploadOptions o;
      o.batch_landmarks = batch;
      o.flight_id = flight_id;
      o.retry_seconds = retry_seconds;
      common::LazyProgressBar bar("upload", !quiet, "batches");
      o.progress = bar.Callback();
      auto r = client::recorder::UploadJournal(*channel, *token, journal, o);
      bar.Finish();
      if (!r.ok()) return r.status();
      std::printf("uploaded flight %s: %lld frames, %lld landmarks in %lld batch(es)\n",
                  r->flight_id.c_str(), static_cast<long long>(r->frames),
                  static_cast<long long>(r->landmarks), static_cast<long long>(r->batches));
      std::printf("  sent %lld (%lld already applied on the server), %lld acknowledged earlier\n",
                  static_cast<long long>(r->sent), static_cast<long long>(r->already_applied),
                  static_cast<long long>(r->skipped));
      std::printf("  NavRank changed for %llu landmark(s), %.2f s\n",
                  static_cast<unsigned long long>(r->navrank_updated), r->seconds);
      if (r->torn_bytes > 0) {
        std::printf(
            "  the journal ended in %lld bytes of an incomplete record (power lost while "
            "writing?): that frame was not sent\n",
            static_cast<long long>(r->torn_bytes));
      }
      return common::OkStatus();
    });
  });
}

}  // namespace navmark::cli
