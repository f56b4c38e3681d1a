#include "host/solver_guard.h"

#include <dlfcn.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>
#include <unordered_map>

#include <dmumps_c.h>

#include "nmpc/mumps_analysis.h"

namespace fms::host::detail {

namespace {

using Entry = void (*)(DMUMPS_STRUC_C*);

struct Copy {
  std::atomic<Entry> entry{nullptr};
  std::mutex mutex;  // one call into this copy at a time
};

struct Guard {
  std::array<Copy, kMaxSolverCopies> copies;
  std::atomic<unsigned> loaded{0};
  std::mutex load_mutex;
  std::string path;  // the linked library's file, for the further copies
  std::mutex instances_mutex;
  std::unordered_map<const DMUMPS_STRUC_C*, unsigned> instances;  // instance -> its copy
};

// Never destroyed: a tracker that outlives the statics still reaches its copy.
Guard& guard() {
  static Guard* const g = new Guard;
  return *g;
}

thread_local unsigned t_lane = 0;

// Copy 0: the dmumps_c the program would have called without this file. Under load_mutex.
void load_own(Guard& g) {
  if (g.loaded.load() > 0) return;
  auto own = reinterpret_cast<Entry>(dlsym(RTLD_NEXT, "dmumps_c"));
  if (!own) return;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(own), &info) != 0 && info.dli_fname) g.path = info.dli_fname;
  g.copies[0].entry.store(own);
  g.loaded.store(1);
}

}  // namespace

void prepare_solver_copies(unsigned lanes) {
  Guard& g = guard();
  std::lock_guard lock(g.load_mutex);
  load_own(g);
  const unsigned want = std::min(lanes, kMaxSolverCopies);
  while (g.loaded.load() > 0 && g.loaded.load() < want && !g.path.empty()) {
    // A new namespace loads the library and everything it needs afresh: its own module
    // variables, its own Fortran runtime.
    void* h = dlmopen(LM_ID_NEWLM, g.path.c_str(), RTLD_NOW | RTLD_LOCAL);
    auto entry = h ? reinterpret_cast<Entry>(dlsym(h, "dmumps_c")) : nullptr;
    if (!entry) break;  // the lanes from here on share copy 0
    const unsigned k = g.loaded.load();
    g.copies[k].entry.store(entry);
    g.loaded.store(k + 1);
  }
}

void set_solver_lane(unsigned lane) {
  t_lane = lane;
}

unsigned solver_copies() {
  Guard& g = guard();
  std::lock_guard lock(g.load_mutex);
  load_own(g);
  return g.loaded.load();
}

}  // namespace fms::host::detail

// Ipopt's one call into MUMPS, bound here in place of the library's (solver_guard.h).
extern "C" void dmumps_c(DMUMPS_STRUC_C* id) {
  using namespace fms::host::detail;
  Guard& g = guard();
  if (g.loaded.load() == 0) {
    std::lock_guard lock(g.load_mutex);
    load_own(g);
  }
  const unsigned loaded = g.loaded.load();
  if (loaded == 0) {
    std::fprintf(stderr, "fms: MUMPS (dmumps_c) is called but not loaded in this process\n");
    std::abort();
  }
  unsigned copy = 0;
  {
    std::lock_guard lock(g.instances_mutex);
    if (id->job == -1) {  // a new instance: the calling lane's copy, for its whole life
      copy = t_lane % loaded;
      g.instances[id] = copy;
    } else if (const auto it = g.instances.find(id); it != g.instances.end()) {
      copy = it->second;
    }
  }
  Copy& c = g.copies[copy];
  {
    std::lock_guard lock(c.mutex);
    fms::nmpc::call_mumps(id, c.entry.load());  // the NMPC's reuse of the analysis, then MUMPS
  }
  if (id->job == -2) {  // the instance is gone
    std::lock_guard lock(g.instances_mutex);
    g.instances.erase(id);
  }
}
