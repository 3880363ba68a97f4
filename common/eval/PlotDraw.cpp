#include "common/eval/PlotDraw.hpp"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace coral::draw {

cv::Scalar Colour(size_t i) {
    static const cv::Scalar kColours[] = {
        {180, 119, 31}, {14, 127, 255},  {44, 160, 44},   {40, 39, 214},  {189, 103, 148},
        {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};
    return kColours[i % (sizeof(kColours) / sizeof(kColours[0]))];
}

void Text(cv::Mat& img, std::string s, cv::Point at, double scale, bool centre, int thickness) {
    for (size_t p = s.find('@'); p != std::string::npos; p = s.find('@', p))
        s.replace(p, 1, " at ");
    int base = 0;
    const cv::Size size = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &base);
    if (centre) at.x -= size.width / 2;
    cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, {0, 0, 0}, thickness, cv::LINE_AA);
}

void YLabel(cv::Mat& img, const std::string& s, const cv::Rect& plot, int x) {
    const int w = std::min(plot.height, 300);
    cv::Mat label(26, w, CV_8UC3, cv::Scalar(255, 255, 255));
    Text(label, s, {w / 2, 19}, 0.55, true);
    cv::rotate(label, label, cv::ROTATE_90_COUNTERCLOCKWISE);
    label.copyTo(img(cv::Rect(x, plot.y + plot.height / 2 - w / 2, label.cols, label.rows)));
}

Status WritePng(const cv::Mat& img, const std::string& png_path) {
    try {
        if (!cv::imwrite(png_path, img)) return Status::BadInput("cannot write " + png_path);
    } catch (const cv::Exception& e) {
        return Status::BadInput("cannot write " + png_path + ": " + e.what());
    }
    return Status::Ok();
}

}  // namespace coral::draw
