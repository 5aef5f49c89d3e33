#include <grandis/grandis.hpp>
#include <cstdio>

int main() {
    grandis::scene<double> s;
    s.silo.orifice_diameter = -0.006;          // a sign error
    try {
        grandis::validate(s);
    } catch (const grandis::invalid_parameter& e) {
        std::printf("%s\n(parameter %s, value %g)\n", e.what(), e.parameter().c_str(), e.value());
        return 0;
    }
    return 1;                                  // not reached: validate() throws
}
