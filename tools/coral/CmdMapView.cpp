// coral map-view: a reference map's places (coloured by run) and, from `coral-client replay
// --json` files, where each query was answered from, as one PNG (common/eval/MapOverview.hpp).
#include <iostream>
#include <nlohmann/json.hpp>

#include "common/core/InputFile.hpp"
#include "common/eval/MapOverview.hpp"
#include "tools/coral/Command.hpp"

namespace {

struct Options {
    std::string map, out, title;
    std::vector<std::string> replays;
};

Eigen::Vector2d Xy(const nlohmann::json& position) {
    return {position.at(0).get<double>(), position.at(1).get<double>()};
}

// The queries of one replay JSON; BAD_INPUT naming the file and the query that is malformed.
coral::Result<std::vector<coral::QueryLine>> ReadReplay(const std::string& path) {
    auto text = coral::ReadFileToString(path, 256u << 20);
    if (!text.ok()) return text.status();
    std::vector<coral::QueryLine> lines;
    size_t i = 0;
    try {
        const nlohmann::json j = nlohmann::json::parse(text.value());
        if (!j.contains("queries") || !j["queries"].is_array())
            return coral::Status::BadInput(path +
                                           ": no \"queries\" array (a coral-client replay --json "
                                           "file is expected)");
        for (; i < j["queries"].size(); ++i) {
            const nlohmann::json& q = j["queries"][i];
            coral::QueryLine line;
            line.query_xy = Xy(q.at("position"));
            line.answered = q.at("status").get<std::string>() == "OK" && q.contains("top1");
            if (line.answered) {
                line.match_xy = Xy(q["top1"].at("position"));
                line.hit = q.at("hit").get<bool>();
            }
            lines.push_back(line);
        }
    } catch (const nlohmann::json::exception& e) {
        return coral::Status::BadInput(path + ": query " + std::to_string(i) + ": " + e.what());
    }
    return lines;
}

int Run(const Options& o) {
    auto fail = [](const coral::Status& s) {
        std::cerr << "coral map-view: " << s.ToString() << "\n";
        return 2;
    };
    auto map = coral::LoadPlaceMap(o.map);
    if (!map.ok()) return fail(map.status());
    std::vector<coral::QueryLine> queries;
    for (const std::string& r : o.replays) {
        auto lines = ReadReplay(r);
        if (!lines.ok()) return fail(lines.status());
        queries.insert(queries.end(), lines->begin(), lines->end());
    }
    coral::MapOverviewConfig c;
    c.title = o.title.empty() ? o.map : o.title;
    if (coral::Status s = coral::WriteMapOverview(*map, queries, c, o.out); !s.ok()) return fail(s);
    std::cout << "map-view: " << o.out << " (" << map->places.size() << " places, "
              << queries.size() << " queries)\n";
    return 0;
}

coral::tools::Registration reg{
    "map-view", [](CLI::App& app, int& exit_code) {
        auto o = std::make_shared<Options>();
        auto* sub = app.add_subcommand(
            "map-view", "PNG of a map's places by run, with a replay's queries drawn as lines");
        sub->add_option("--map", o->map, "Reference map file")
            ->required()
            ->check(CLI::ExistingFile);
        sub->add_option("--out", o->out, "PNG file to write")->required();
        sub->add_option("--replay", o->replays,
                        "coral-client replay --json output (repeat): each query as a line from "
                        "its true position to its top-1 place")
            ->check(CLI::ExistingFile);
        sub->add_option("--title", o->title, "Title (default: the map's path)");
        sub->callback([o, &exit_code] { exit_code = Run(*o); });
    }};

}  // namespace
