// coral plot: a line plot (PNG) of columns of a CSV against one of them, for benchmark sweeps
// (scripts/bench-service writes summary.csv: latency against robots).
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "common/core/InputFile.hpp"
#include "common/eval/LinePlot.hpp"
#include "tools/coral/Command.hpp"

namespace {

struct Options {
    std::string csv, out, x, title, y_label;
    std::vector<std::string> y;
    bool log2_x = false, log10_y = false;
};

std::vector<std::string> SplitCsv(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
        while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
        out.push_back(cell);
    }
    return out;
}

int Run(const Options& o) {
    auto text = coral::ReadFileToString(o.csv, 64u << 20);
    if (!text.ok()) {
        std::cerr << "coral plot: " << text.status().ToString() << "\n";
        return 2;
    }
    std::stringstream in(text.value());
    std::string line;
    if (!std::getline(in, line)) {
        std::cerr << "coral plot: " << o.csv << " is empty\n";
        return 2;
    }
    const std::vector<std::string> head = SplitCsv(line);
    auto column = [&](const std::string& name) -> int {
        for (size_t i = 0; i < head.size(); ++i)
            if (head[i] == name) return static_cast<int>(i);
        return -1;
    };
    const int xc = column(o.x);
    if (xc < 0) {
        std::cerr << "coral plot: " << o.csv << " has no column '" << o.x << "'\n";
        return 2;
    }
    std::vector<int> ycs;
    for (const std::string& y : o.y) {
        if (column(y) < 0) {
            std::cerr << "coral plot: " << o.csv << " has no column '" << y << "'\n";
            return 2;
        }
        ycs.push_back(column(y));
    }
    std::vector<double> x;
    std::vector<coral::LineSeries> series(o.y.size());
    for (size_t s = 0; s < o.y.size(); ++s) series[s].label = o.y[s];
    int row = 1;
    auto number = [](const std::string& cell, double& v) {
        try {
            size_t used = 0;
            v = std::stod(cell, &used);
            return used == cell.size();
        } catch (const std::exception&) {
            return false;
        }
    };
    while (std::getline(in, line)) {
        ++row;
        if (line.empty()) continue;
        const std::vector<std::string> cells = SplitCsv(line);
        double xv;
        if (static_cast<int>(cells.size()) <= xc || !number(cells[xc], xv)) {
            std::cerr << "coral plot: " << o.csv << " row " << row << ": '" << o.x
                      << "' is not a number\n";
            return 2;
        }
        x.push_back(xv);
        for (size_t s = 0; s < ycs.size(); ++s) {
            double v = NAN;
            if (static_cast<int>(cells.size()) > ycs[s] && !number(cells[ycs[s]], v)) v = NAN;
            series[s].y.push_back(v);
        }
    }
    coral::LinePlotConfig c;
    c.title = o.title.empty() ? o.csv : o.title;
    c.x_label = o.x;
    c.y_label = o.y_label;
    c.log2_x = o.log2_x;
    c.log10_y = o.log10_y;
    const coral::Status s = coral::WriteLinePlot(x, series, c, o.out);
    if (!s.ok()) {
        std::cerr << "coral plot: " << s.ToString() << "\n";
        return 2;
    }
    std::cout << "plot: " << o.out << "\n";
    return 0;
}

coral::tools::Registration reg{
    "plot", [](CLI::App& app, int& exit_code) {
        auto o = std::make_shared<Options>();
        auto* sub = app.add_subcommand(
            "plot", "Line plot (PNG) of CSV columns against one column (benchmark sweeps)");
        sub->add_option("--csv", o->csv, "CSV file with a header row")
            ->required()
            ->check(CLI::ExistingFile);
        sub->add_option("--x", o->x, "Column for the x axis")->required();
        sub->add_option("--y", o->y, "Columns to draw (one line each)")->required();
        sub->add_option("--out", o->out, "PNG file to write")->required();
        sub->add_option("--title", o->title, "Title (default: the CSV's path)");
        sub->add_option("--y-label", o->y_label, "Y axis title");
        sub->add_flag("--log2-x", o->log2_x, "Log2 x axis (counts: 1, 2, 4, 8, 16)");
        sub->add_flag("--log-y", o->log10_y, "Log10 y axis");
        sub->callback([o, &exit_code] { exit_code = Run(*o); });
    }};

}  // namespace
