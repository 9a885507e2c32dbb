#pragma once
// The processes of one `rins` command (docs/DESIGN.md §3.4, "Monte Carlo over MPI"). Under mpirun
// (Open MPI sets OMPI_COMM_WORLD_SIZE in every process it starts) and with rins built with MPI
// (RINS_HAVE_MPI), MPI is initialised on the first call of processes() and finalised at exit; the
// command then runs on every rank, each rank doing its share of the independent runs, and rank 0
// gathers, reduces, prints and writes. Started without mpirun, MPI is never initialised and this
// is one process, rank 0 of 1, whatever the build. Only the calling (main) thread uses MPI.

#include <string>
#include <vector>

namespace rins::tools {

class Processes {
 public:
  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }
  bool distributed() const { return size_ > 1; }

  /// Every process passes its bytes; rank 0 gets them all, in rank order (the others get {}).
  std::vector<std::vector<char>> gather(const std::vector<char>& mine) const;

  /// Every process passes its doubles; every process gets them all, in rank order.
  std::vector<std::vector<double>> all_gather(const std::vector<double>& mine) const;

  /// Ends every process of the run with exit status `code` (MPI_Abort; std::exit in one process).
  [[noreturn]] void abort(int code) const;

  Processes(const Processes&) = delete;
  Processes& operator=(const Processes&) = delete;

 private:
  Processes();
  ~Processes();
  friend const Processes& processes();
  int rank_ = 0, size_ = 1;
  bool mpi_ = false;
};

/// The processes of this command (initialises MPI on first use under mpirun, see above). Throws
/// std::runtime_error when started by mpirun with more than one process but built without MPI:
/// every process would run the whole command and write the same files.
const Processes& processes();

/// Runs j of n (0-based) that process `rank` of `size` does: j ≡ rank (mod size), ascending. The
/// run → seed assignment stays seed = first + j, so it does not depend on the number of processes.
std::vector<int> runs_of_rank(int n, int rank, int size);

}  // namespace rins::tools
