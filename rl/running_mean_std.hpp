#pragma once
// Running mean and variance of a scalar stream, as Tianshou 0.5.1's RunningMeanStd (used for the
// returns when rew_norm is on, docs/reference-code.md R§5.1).
#include <cstddef>

namespace sapps {

// Starts at mean 0, var 1, count 0, as Tianshou's (count 0, unlike the 1e-4 of Gymnasium's and
// OpenAI Baselines'): the first batch therefore replaces the prior entirely.
struct RunningMeanStd {
  double mean = 0, var = 1, count = 0;

  // Merges one batch with the parallel formula of Chan et al.; the batch variance is the
  // population one (numpy's ddof 0). An empty batch changes nothing (numpy would give NaN).
  void update(const double* x, size_t n) {
    if (n == 0) return;
    double batch_mean = 0;
    for (size_t i = 0; i < n; ++i) batch_mean += x[i];
    batch_mean /= double(n);
    double batch_var = 0;  // two passes, as numpy.var: no cancellation for large means
    for (size_t i = 0; i < n; ++i) batch_var += (x[i] - batch_mean) * (x[i] - batch_mean);
    batch_var /= double(n);

    const double batch_count = double(n);
    const double delta = batch_mean - mean;
    const double total = count + batch_count;
    const double m2 = var * count + batch_var * batch_count + delta * delta * count * batch_count / total;
    mean += delta * batch_count / total;
    var = m2 / total;
    count = total;
  }
};

}  // namespace sapps
