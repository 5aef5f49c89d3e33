// A user's program on grandis::study: a study file of one geometry, read by the library's parser.
#include <cstdio>
#include <fstream>

#include <grandis/study/study_file.hpp>

int main() {
    {
        std::ofstream f("consumer.study");
        f << "geometry g12 Ds=0.012 Do=0.006 rho=2500 grains=700 dt=5e-6\npressures 4e4 0\n";
    }
    const auto study = grandis::study::parse_study_file("consumer.study");
    std::printf("%zu geometry, %s\n", study.geometries.size(), study.geometries.at(0).name.c_str());
    return study.geometries.size() == 1 && study.geometries[0].name == "g12" ? 0 : 1;
}
