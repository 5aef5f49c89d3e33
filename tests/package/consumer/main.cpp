// A user's program: the Hagen rate of the paper's reference silo.
#include <cmath>
#include <cstdio>

#include <grandis/grandis.hpp>

int main() {
    grandis::scene<double> s;
    const double q = grandis::flow::hagen_rate(s);
    std::printf("Q_hagen = %.9g kg/s\n", q);
    return std::abs(q - 3.1268717e-3) < 1e-9 ? 0 : 1;
}
