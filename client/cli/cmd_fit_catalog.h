#pragma once
// `anacal-cli fit catalog`, added to the `fit` command by register_fit (cmd_fit.cpp).
#include "commands.h"

namespace anacal::cli {
void add_fit_catalog(CLI::App& fit, const GlobalOptions& global);
}
