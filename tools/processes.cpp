#include "tools/processes.hpp"

#include <cstdlib>
#include <limits>
#include <stdexcept>

#ifdef RINS_HAVE_MPI
#include <mpi.h>
#endif

namespace rins::tools {
namespace {

/// The world size Open MPI's launcher gives this process, 0 when it was not started by mpirun.
int launcher_size() {
  const char* s = std::getenv("OMPI_COMM_WORLD_SIZE");
  return s ? std::atoi(s) : 0;
}

#ifdef RINS_HAVE_MPI
void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}

int count_of(std::size_t n) {
  if (n > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::runtime_error("MPI: a message of more than 2 GiB");
  return static_cast<int>(n);
}

/// The offsets of pieces of `counts` elements laid end to end, and their total.
std::vector<int> displacements(const std::vector<int>& counts, std::size_t& total) {
  std::vector<int> displs;
  total = 0;
  for (int c : counts) displs.push_back(count_of(total)), total += static_cast<std::size_t>(c);
  count_of(total);
  return displs;
}

/// `all` cut back into the pieces of the ranks.
template <typename T>
std::vector<std::vector<T>> pieces(const std::vector<T>& all, const std::vector<int>& counts,
                                   const std::vector<int>& displs) {
  std::vector<std::vector<T>> out;
  for (std::size_t r = 0; r < counts.size(); ++r)
    out.emplace_back(all.begin() + displs[r], all.begin() + displs[r] + counts[r]);
  return out;
}
#endif

}  // namespace

Processes::Processes() {
  const int launched = launcher_size();
#ifdef RINS_HAVE_MPI
  if (launched > 0) {
    int provided = 0;
    check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
    mpi_ = true;
    check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
    check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
  }
#else
  if (launched > 1)
    throw std::runtime_error("started by mpirun with " + std::to_string(launched) +
                             " processes, but this rins was built without MPI (install libopenmpi-dev and rebuild)");
#endif
}

Processes::~Processes() {
#ifdef RINS_HAVE_MPI
  if (mpi_) MPI_Finalize();
#endif
}

const Processes& processes() {
  static const Processes p;
  return p;
}

std::vector<std::vector<char>> Processes::gather(const std::vector<char>& mine) const {
  if (!distributed()) return {mine};
#ifdef RINS_HAVE_MPI
  int n = count_of(mine.size());
  std::vector<int> counts(root() ? static_cast<std::size_t>(size_) : 0);
  check(MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Gather");
  std::size_t total = 0;
  const std::vector<int> displs = displacements(counts, total);
  std::vector<char> all(total);
  check(MPI_Gatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), displs.data(), MPI_BYTE, 0, MPI_COMM_WORLD),
        "MPI_Gatherv");
  return pieces(all, counts, displs);
#else
  return {mine};
#endif
}

std::vector<std::vector<double>> Processes::all_gather(const std::vector<double>& mine) const {
  if (!distributed()) return {mine};
#ifdef RINS_HAVE_MPI
  int n = count_of(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(size_));
  check(MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Allgather");
  std::size_t total = 0;
  const std::vector<int> displs = displacements(counts, total);
  std::vector<double> all(total);
  check(MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE,
                       MPI_COMM_WORLD),
        "MPI_Allgatherv");
  return pieces(all, counts, displs);
#else
  return {mine};
#endif
}

void Processes::abort(int code) const {
#ifdef RINS_HAVE_MPI
  if (mpi_) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

std::vector<int> runs_of_rank(int n, int rank, int size) {
  std::vector<int> v;
  for (int j = rank; j < n; j += size) v.push_back(j);
  return v;
}

}  // namespace rins::tools
