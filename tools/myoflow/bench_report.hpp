#pragma once
// What every `myoflow bench` results folder carries besides its figures: the exact command and
// the machine it ran on (machine.txt), so a number is never read without its conditions.

#include <string>
#include <vector>

namespace myoflow::tool {

/// The results folder `requested`, created, as an absolute path.
std::string results_dir(const std::string& requested);

/// argv as one shell-quotable line ('...' around words that need it).
std::string shell_join(int argc, const char* const* argv);

/// machine.txt: the command, working directory, date, uname, the commit of the checkout that
/// `checkout_path` is in, memory, load average and lscpu. `work` holds the helper processes'
/// output. `cpu_line` receives a one-line CPU description ("AMD EPYC, 2 CPUs").
std::string machine_summary(const std::string& work, const std::string& command, const std::string& checkout_path,
                            std::string& cpu_line);
/// The same, for myoflow's own checkout, with a scratch folder of its own.
std::string machine_summary(const std::string& command, std::string& cpu_line);

/// The middle value of v (the mean of the two middle ones for an even count); 0 for none. The
/// benches report it over their rounds.
double median(std::vector<double> v);
/// "**median** (min–max)" of v to two decimals, as the benches' round tables give a ratio; "" for none.
std::string median_range(const std::vector<double>& v);

}  // namespace myoflow::tool
