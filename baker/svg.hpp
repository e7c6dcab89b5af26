// A small SVG plot writer for the training report (baker-internal): panels with axes, ticks,
// polylines, markers and a title. Output is plain SVG 1.1 text.
#pragma once

#include <string>
#include <vector>

namespace pneuma::baker::svg {

// Escapes <, > and & for SVG and HTML text.
std::string esc(const std::string& s);

struct Color {
    int r = 0, g = 0, b = 0;
};
// Breathing-type colour: blue (s = 0, stomach) to red (s = 1, chest), as in the paper's figures.
Color type_color(double s);

class Panel {
public:
    Panel(std::string title, std::string xlabel, std::string ylabel) : title_(std::move(title)), xlabel_(std::move(xlabel)), ylabel_(std::move(ylabel)) {}
    void line(const std::vector<double>& x, const std::vector<double>& y, Color c, double width = 1.5, bool dashed = false);
    void points(const std::vector<double>& x, const std::vector<double>& y, Color c, double radius = 2.0);
    void bars(const std::vector<double>& x, const std::vector<double>& height, double bar_width, Color c);
    void legend(const std::string& text, Color c) { legend_.push_back({text, c}); }
    // Renders into a rectangle of the document.
    void render(std::string& out, double x0, double y0, double w, double h) const;

private:
    struct Series {
        std::vector<double> x, y;
        Color c;
        double width;
        int kind;  // 0 line, 1 points, 2 bars
        bool dashed;
    };
    std::string title_, xlabel_, ylabel_;
    std::vector<Series> series_;
    std::vector<std::pair<std::string, Color>> legend_;
};

// Lays out panels in a grid (columns across) under a document title.
std::string document(const std::string& title, const std::vector<Panel>& panels, int columns, double panel_w = 360, double panel_h = 280);

}  // namespace pneuma::baker::svg
