// The sparse solver under the trackers' Ipopt (internal): MUMPS, which is not thread-safe. Its
// factorisation keeps state in Fortran module variables (dmumps_load, dmumps_buf, ...), one set
// per loaded library, so two threads factorising at once corrupt each other. Ipopt 3.14 puts
// a mutex round its MUMPS calls; the 3.11 we link has none. This file gives the process one:
// solver_guard.cpp defines dmumps_c, the only MUMPS entry Ipopt calls, which the dynamic linker
// binds Ipopt to in place of the library's, and forwards each call to a copy of MUMPS under that
// copy's mutex, through the NMPC's nmpc::call_mumps (which skips an analysis that would repeat
// the instance's last one exactly; fms_nmpc's own weak dmumps_c does the same without the
// guard). Copy 0 is the one the program linked; lanes 1..n-1 of the host's pool get their
// own copies, each loaded in its own link-map namespace (dlmopen) with its own module variables,
// so the lanes factorise in parallel. A MUMPS instance stays with the copy it was made in (its
// state lives there): the copy of the lane of the thread that made it. If a copy cannot be
// loaded its lanes share copy 0, serialised by its mutex: slower, never wrong.
#pragma once

namespace fms::host::detail {

// Loads the copies for lanes 1..lanes-1 (once each, kept for the process's life; at most
// kMaxSolverCopies in all). Any thread.
void prepare_solver_copies(unsigned lanes);
// The lane whose copy the calling thread's new MUMPS instances use (default 0). Per thread.
void set_solver_lane(unsigned lane);
// How many copies are loaded (1: only the program's own; 0: MUMPS not found in the process).
unsigned solver_copies();

inline constexpr unsigned kMaxSolverCopies = 8;

}  // namespace fms::host::detail
