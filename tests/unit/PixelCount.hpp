#pragma once
// Pixels of exactly one BGR colour in a CV_8UC3 image: how the plot tests find a drawn series.
#include <opencv2/core.hpp>

namespace coral::testing {

inline int PixelsOfColour(const cv::Mat& img, const cv::Scalar& bgr) {
    int n = 0;
    for (int r = 0; r < img.rows; ++r)
        for (int c = 0; c < img.cols; ++c) {
            const cv::Vec3b p = img.at<cv::Vec3b>(r, c);
            n += p[0] == bgr[0] && p[1] == bgr[1] && p[2] == bgr[2];
        }
    return n;
}

}  // namespace coral::testing
