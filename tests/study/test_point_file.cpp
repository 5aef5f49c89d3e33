// The sealed point files (study/point_file.hpp) and the scheduler (study/scheduler.hpp):
// the one reader refuses a point whose JSON is tampered with or truncated, or whose CSV
// is not the one its JSON names, saying which file and why; the scheduler runs a tiny
// study through its observer (nothing printed), skips what is finished, and runs again
// a tampered and a truncated point to the same CSV; a second process on the folder is
// refused; a stop request saves the running points, and the rest follows on a rerun.
#include <doctest/doctest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <grandis/study/point_file.hpp>
#include <grandis/study/scheduler.hpp>

namespace {

namespace fs = std::filesystem;
using namespace grandis;

std::string read_bytes(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
void write_bytes(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

fs::path fresh(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("grandis-test-study-" + name);
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

// What the observer heard.
class recorder final : public study::study_observer {
public:
    std::atomic<int> stop{0};
    int stop_after_finished{-1};  ///< ask to stop once this many points finished
    std::vector<std::string> notes, finished_ids, failed_ids;
    int progress_calls{0}, final_calls{0};
    int stop_requested() override { return stop.load(); }
    void progress(const study::study_progress& p, bool final) override {
        ++progress_calls;
        final_calls += final;
        last = p;
    }
    void finished(const study::task& t) override {
        finished_ids.push_back(t.id);
        if (stop_after_finished >= 0 && static_cast<int>(finished_ids.size()) >= stop_after_finished) stop = 15;
    }
    void failed(const study::task& t) override { failed_ids.push_back(t.id + ": " + t.message); }
    void note(const std::string& m) override { notes.push_back(m); }
    study::study_progress last;
};

const char* const tiny =
    "defaults d=0.001 rho=2500 grains=40 dt=5e-6 t_max=0.03 sample_interval=0.002 ke_threshold=1e-9 stall_time=0.05 seeds=1,2\n"
    "geometry a Ds=0.008 Do=0.005\n"
    "masses 0 0.005\n";

study::study_run make_run(const fs::path& dir, int jobs = 2) {
    write_bytes(dir / "tiny.study", tiny);
    study::study_options o;
    o.jobs = jobs;
    o.poll = 0.01;
    o.progress_every = 0;
    return study::study_run(study::parse_study_file((dir / "tiny.study").string()), dir, o);
}

}  // namespace

TEST_CASE("the one reader checks the seal and the CSV's hash") {
    const fs::path dir = fresh("seal");
    study::json_object j;
    j.add("format", study::point_format).add("id", "p").add("scene", study::json_object{}.add("Ds_m", 0.012)).add("outcome", "emptied");
    const std::string csv = "t_s,M_kg\n0,1\n";
    j.add("csv_fnv1a64", study::hex64(dem::fnv1a64(csv.data(), csv.size())));
    study::write_point(dir, "p", csv, j);
    const fs::path js = dir / "points" / "p.json";
    const auto p = study::read_point(js);
    CHECK(p.string("id") == "p");
    CHECK(p.number("Ds_m") == 0.012);
    CHECK(p.csv == csv);
    CHECK(p.table().header == std::vector<std::string>{"t_s", "M_kg"});
    CHECK(study::point_paths(dir) == std::vector<fs::path>{js});
    const std::string good = read_bytes(js);
    CHECK(good.rfind(", \"check\": \"") != std::string::npos);
    auto refused = [&](const std::string& json, const std::string& csv_text, const fs::path& at, const std::string& why) {
        write_bytes(js, json);
        write_bytes(dir / "points" / "p.csv", csv_text);
        try {
            (void)study::read_point(js);
            FAIL("read a damaged point");
        } catch (const study::damaged_point& e) {
            CHECK(e.why() == why);
            CHECK(e.path() == at.string());
            CHECK(std::string(e.what()) == "'" + at.string() + "': " + why);
        }
        CHECK(study::point_damage(json, csv_text) == why);
    };
    std::string tampered = good;
    tampered[tampered.find("emptied")] = 'E';
    refused(tampered, csv, js, "its JSON does not match its check (damaged)");
    refused(good.substr(0, good.size() / 2), csv, js, "its JSON is incomplete");
    refused(good.substr(0, good.size() - 5), csv, js, "its JSON is incomplete");
    refused(good, csv + "1,0\n", dir / "points" / "p.csv", "its CSV is missing or damaged");
    refused(good, "", dir / "points" / "p.csv", "its CSV is missing or damaged");
    // unsealed: a point written by hand is not a finished point
    refused("{\"format\": \"grandis-study-point 1\", \"id\": \"p\"}\n", csv, js, "its JSON is incomplete");
    write_bytes(js, good);
    write_bytes(dir / "points" / "p.csv", csv);
    CHECK_NOTHROW((void)study::read_point(js));
    fs::remove(js);
    CHECK_THROWS_AS((void)study::read_point(js), study::damaged_point);
}

TEST_CASE("the scheduler runs a tiny study, reruns a tampered and a truncated point to the same files") {
    const fs::path dir = fresh("scheduler");
    auto run = make_run(dir);
    CHECK(run.tasks().size() == 6);  // 2 columns, 4 points
    for (const auto& p : run.plan()) CHECK(!p.finished);
    recorder first;
    const auto s = run.run(first);
    CHECK(s.points == 4);
    CHECK(s.ran == 4);
    CHECK(s.failed == 0);
    CHECK(s.columns_built == 2);
    CHECK(s.stop_signal == 0);
    CHECK(first.finished_ids.size() == 4);
    CHECK(first.failed_ids.empty());
    CHECK(first.final_calls == 1);
    CHECK(first.last.finished == 4);
    std::map<std::string, std::string> csv;
    for (const auto& f : study::point_paths(dir)) {
        const auto p = study::read_point(f);  // every point is sealed and intact
        CHECK(p.string("scene_key").has_value());
        csv[f.stem().string()] = p.csv;
    }
    REQUIRE(csv.size() == 4);

    // finished: skipped
    {
        auto again = make_run(dir);
        for (const auto& p : again.plan()) CHECK(p.finished);
        recorder r;
        const auto s2 = again.run(r);
        CHECK(s2.skipped == 4);
        CHECK(s2.ran == 0);
        CHECK(r.notes.empty());
    }
    // one point tampered with, one truncated: named, run again, to the same CSV
    const fs::path tampered = dir / "points" / "a_Mp0_s1.json", cut = dir / "points" / "a_Mp0.005_s2.json";
    std::string t = read_bytes(tampered);
    t[t.find("\"settled\": ") + 11] = 'X';
    write_bytes(tampered, t);
    const std::string c = read_bytes(cut);
    write_bytes(cut, c.substr(0, c.size() - 20));
    auto rerun = make_run(dir);
    std::size_t to_run = 0;
    for (const auto& p : rerun.plan())
        if (!p.finished) {
            ++to_run;
            CHECK((p.again == "its JSON does not match its check (damaged)" || p.again == "its JSON is incomplete"));
        }
    CHECK(to_run == 2);
    recorder r;
    const auto s3 = rerun.run(r);
    CHECK(s3.rerun_damaged == 2);
    CHECK(s3.ran == 2);
    CHECK(s3.skipped == 2);
    REQUIRE(r.notes.size() == 2);
    CHECK(r.notes[0] == "a_Mp0_s1: its JSON does not match its check (damaged); running it again");
    CHECK(r.notes[1] == "a_Mp0.005_s2: its JSON is incomplete; running it again");
    for (const auto& f : study::point_paths(dir)) CHECK(study::read_point(f).csv == csv[f.stem().string()]);

    // a second process on the folder is refused while the first holds the lock
    {
        const int fd = ::open((dir / ".lock").c_str(), O_RDWR);
        REQUIRE(fd >= 0);
        REQUIRE(::flock(fd, LOCK_EX | LOCK_NB) == 0);
        auto busy = make_run(dir);
        recorder b;
        CHECK_THROWS_AS(busy.run(b), study::study_busy);
        ::close(fd);
    }
}

TEST_CASE("a stop request saves the running points; the rerun ends with the uninterrupted files") {
    const fs::path dir = fresh("stop"), reference = fresh("stop-reference");
    {
        auto whole = make_run(reference, 1);
        recorder r;
        REQUIRE(whole.run(r).ran == 4);
    }
    auto run = make_run(dir, 1);
    recorder r;
    r.stop_after_finished = 1;
    const auto s = run.run(r);
    CHECK(s.stop_signal == 15);
    CHECK(s.ran >= 1);
    CHECK(s.left == 4 - s.ran);
    auto rest = make_run(dir, 1);
    recorder r2;
    const auto s2 = rest.run(r2);
    CHECK(s2.stop_signal == 0);
    CHECK(s2.skipped + s2.ran == 4);
    for (const auto& f : study::point_paths(reference)) CHECK(study::read_point(dir / "points" / f.filename()).csv == study::read_point(f).csv);
}
