// Image quality metrics that see what people see, for benchmarks and tests: PSNR, and SSIM as
// Wang, Bovik, Sheikh and Simoncelli (2004) define it — on luma, local statistics under an
// 11×11 Gaussian window (σ = 1.5), population (co)variances, C1 = (0.01 L)², C2 = (0.03 L)²
// with L = 1 — matching scikit-image's
//   structural_similarity(a, b, gaussian_weights=True, sigma=1.5, use_sample_covariance=False,
//                         data_range=1)
// (its window truncated at 3.5 σ, edges reflected), so the numbers can be checked against it.
// Frames are interleaved float RGB(A) with values in [0, 1] (clamped when read).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace zc::image {

// PSNR over all colour channels (peak 1). Infinite when identical.
double ImagePsnr(std::span<const float> a, std::span<const float> b);

// Rec. 601 luma of each pixel: 0.299 R + 0.587 G + 0.114 B.
std::vector<double> Luma(std::span<const float> pixels, int width, int height, int channels);

// The map of local SSIM values of two luma images (width × height, row-major).
std::vector<double> SsimMap(const std::vector<double>& a, const std::vector<double>& b, int width,
                            int height);

// Pixels where the reference shows something: any colour channel above the background's
// (black unless given), or alpha > 0 for RGBA frames.
std::vector<uint8_t> ForegroundMask(std::span<const float> reference, int width, int height,
                                    int channels, const float* background = nullptr);

// Mean SSIM over the pixels of `mask` (all pixels when empty); 1 when the mask is empty of pixels.
double ForegroundSsim(std::span<const float> a, std::span<const float> b, int width, int height,
                      int channels, const std::vector<uint8_t>& mask);

}  // namespace zc::image
