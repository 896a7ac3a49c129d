#pragma once
// The binpick subcommands; each adds itself to the app and returns what runs it.
#include "../cli_common.hpp"
#include "../command_table.hpp"

namespace binpick::cli {

Command add_parts(CLI::App& app);
Command add_cell(CLI::App& app);
Command add_views(CLI::App& app);
Command add_recognize(CLI::App& app);
Command add_step(CLI::App& app);
Command add_eval(CLI::App& app);
Command add_bench(CLI::App& app);
Command add_plan_view(CLI::App& app);
Command add_serve(CLI::App& app);
Command add_show(CLI::App& app);
#ifdef BINPICK_WITH_SIM
Command add_simulate(CLI::App& app);
Command add_train(CLI::App& app);
Command add_run(CLI::App& app);
#endif

}  // namespace binpick::cli
