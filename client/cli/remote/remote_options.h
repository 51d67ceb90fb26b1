#pragma once
// Global options of every command that talks to anacald (kept free of gRPC headers so commands.h
// stays light). The remote layer in remote.h turns them into a channel and call contexts.
#include <string>

namespace anacal::cli::remote {

struct RemoteOptions {
  std::string server;      // --server; else $ANACAL_SERVER; else 127.0.0.1:50051
  std::string token_file;  // --token-file; else $ANACAL_TOKEN_FILE (first line = the bearer token)
  std::string tls_ca;      // --tls-ca PEM; else $ANACAL_TLS_CA; set = TLS channel
  std::string progress = "auto";  // --progress auto|bar|log|json
  double deadline_s = 0;   // --deadline; 0 = the command's own generous default
};

}  // namespace anacal::cli::remote
