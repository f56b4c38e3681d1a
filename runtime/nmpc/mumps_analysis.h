// MUMPS's symbolic analysis of the KKT matrix, made once per structure instead of once per
// Ipopt solve (issue 30). Ipopt 3.11.9 asks MUMPS to analyse the matrix (JOB = 1: ordering,
// elimination tree, memory estimate) at the start of every ReOptimizeTNLP, even with
// warm_start_same_structure, although the NMPC's structure never changes: it was 15-18 % of a
// control step. call_mumps sits between Ipopt and MUMPS and skips an analysis that would repeat
// the last one exactly; MUMPS then factorises (JOB = 2) with the analysis it already holds, as
// its documentation allows for a matrix of unchanged structure, so the numbers are the same.
//
// Ipopt's one call into MUMPS is dmumps_c. fms_nmpc defines a weak dmumps_c that passes every
// call through call_mumps to the library's; a program that binds dmumps_c itself (the host's
// solver guard, which gives each thread lane its own MUMPS copy) calls call_mumps with the
// entry it chose.
#pragma once

#include <dmumps_c.h>

namespace fms::nmpc {

using MumpsEntry = void (*)(DMUMPS_STRUC_C*);

// entry(id), except a JOB = 1 on an instance whose last successful analysis had the same
// sym, par, n, nz, row and column indices, ICNTL and CNTL, and read no values (ICNTL(6) = 0
// no matching, ICNTL(8) = 0 no scaling, ICNTL(7) != 1 no given order, ICNTL(12) <= 1): that one
// returns at once with INFO(1) = 0. JOB = -1 and -2 (a new or ended instance) forget it.
// Thread-safe: its table has its own lock, never held across entry.
void call_mumps(DMUMPS_STRUC_C* id, MumpsEntry entry);

// Analyses run and skipped by call_mumps in this process, for the tests and the benchmark.
struct MumpsAnalyses {
  long long run = 0;
  long long reused = 0;
};
MumpsAnalyses mumps_analyses();

}  // namespace fms::nmpc
