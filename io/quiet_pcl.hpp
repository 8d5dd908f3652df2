#pragma once
/// Silences PCL's console while our readers call it: PCL prints its own diagnostics for every
/// failure, ours are more specific. The caller's level is restored afterwards.
#include <pcl/console/print.h>

namespace fcgrasp {

class QuietPcl {
  public:
    QuietPcl() : saved_(pcl::console::getVerbosityLevel()) {
        pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    }
    ~QuietPcl() { pcl::console::setVerbosityLevel(saved_); }
    QuietPcl(const QuietPcl&) = delete;
    QuietPcl& operator=(const QuietPcl&) = delete;

  private:
    pcl::console::VERBOSITY_LEVEL saved_;
};

}  // namespace fcgrasp
