#include "nmpc/mumps_analysis.h"

#include <dlfcn.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iterator>
#include <mutex>
#include <unordered_map>
#include <vector>

namespace fms::nmpc {

namespace {

// What an analysis depended on.
struct Analysed {
  MUMPS_INT sym = 0, par = 0, n = 0, nz = 0;
  std::vector<MUMPS_INT> irn, jcn;
  std::vector<MUMPS_INT> icntl;
  std::vector<DMUMPS_REAL> cntl;
};

struct Table {
  std::mutex mutex;
  std::unordered_map<const DMUMPS_STRUC_C*, Analysed> last;  // instance -> its last analysis
  long long run = 0, reused = 0;
};

// Never destroyed: an instance ended during static destruction still finds it.
Table& table() {
  static Table* const t = new Table;
  return *t;
}

// Whether the analysis reads only the structure and the controls.
bool structure_only(const DMUMPS_STRUC_C& id) {
  return id.icntl[5] == 0 && id.icntl[7] == 0 && id.icntl[6] != 1 && id.icntl[11] <= 1 &&
         id.icntl[4] == 0 && id.icntl[17] == 0 && id.icntl[18] == 0;
}

Analysed describe(const DMUMPS_STRUC_C& id) {
  Analysed a;
  a.sym = id.sym;
  a.par = id.par;
  a.n = id.n;
  a.nz = id.nz;
  const auto nz = static_cast<std::size_t>(std::max<MUMPS_INT>(id.nz, 0));
  if (id.irn) a.irn.assign(id.irn, id.irn + nz);
  if (id.jcn) a.jcn.assign(id.jcn, id.jcn + nz);
  a.icntl.assign(std::begin(id.icntl), std::end(id.icntl));
  a.cntl.assign(std::begin(id.cntl), std::end(id.cntl));
  return a;
}

bool same(const Analysed& a, const DMUMPS_STRUC_C& id) {
  const auto nz = static_cast<std::size_t>(std::max<MUMPS_INT>(id.nz, 0));
  return a.sym == id.sym && a.par == id.par && a.n == id.n && a.nz == id.nz && id.irn && id.jcn &&
         a.irn.size() == nz && std::equal(a.irn.begin(), a.irn.end(), id.irn) &&
         std::equal(a.jcn.begin(), a.jcn.end(), id.jcn) &&
         std::equal(a.icntl.begin(), a.icntl.end(), std::begin(id.icntl)) &&
         std::equal(a.cntl.begin(), a.cntl.end(), std::begin(id.cntl));
}

}  // namespace

void call_mumps(DMUMPS_STRUC_C* id, MumpsEntry entry) {
  Table& t = table();
  if (id->job == 1 && structure_only(*id)) {
    {
      std::lock_guard lock(t.mutex);
      const auto it = t.last.find(id);
      if (it != t.last.end() && same(it->second, *id)) {
        ++t.reused;
        id->info[0] = 0;
        id->info[1] = 0;
        return;
      }
    }
    entry(id);
    std::lock_guard lock(t.mutex);
    ++t.run;
    if (id->info[0] >= 0)
      t.last[id] = describe(*id);
    else
      t.last.erase(id);
    return;
  }
  if (id->job == 1 || id->job == -1 || id->job == -2) {
    std::lock_guard lock(t.mutex);
    t.last.erase(id);  // another kind of analysis, a new instance, or the end of one
    if (id->job == 1) ++t.run;
  }
  entry(id);
}

MumpsAnalyses mumps_analyses() {
  Table& t = table();
  std::lock_guard lock(t.mutex);
  return {t.run, t.reused};
}

}  // namespace fms::nmpc

// Ipopt's call into MUMPS, bound here (weakly: a program's own dmumps_c takes precedence and
// calls call_mumps itself) in place of the library's, which it forwards to.
extern "C" __attribute__((weak)) void dmumps_c(DMUMPS_STRUC_C* id) {
  static const fms::nmpc::MumpsEntry library =
      reinterpret_cast<fms::nmpc::MumpsEntry>(dlsym(RTLD_NEXT, "dmumps_c"));
  if (!library) {
    std::fprintf(stderr, "fms: MUMPS (dmumps_c) is called but not loaded in this process\n");
    std::abort();
  }
  fms::nmpc::call_mumps(id, library);
}
