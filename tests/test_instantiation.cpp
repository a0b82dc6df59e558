// Explicit instantiation of every shipped configuration, in float and double, so that every
// member of the calibrator and of each policy compiles (templates are otherwise only checked
// where they are used).
#include "catch.hpp"

#include "autocal/autocal.hpp"

template class autocal::calibrator<autocal::configs::paper>;
template class autocal::calibrator<autocal::configs::paper_float>;
template class autocal::calibrator<autocal::configs::general>;
template class autocal::calibrator<autocal::configs::general_float>;
template class autocal::calibrator<autocal::configs::accurate>;
template class autocal::calibrator<autocal::configs::accurate_float>;
template class autocal::calibrator<autocal::configs::gnss_free>;
template class autocal::calibrator<autocal::configs::gnss_free_float>;

template class autocal::filters::linear_kalman<double, 6, 2>;
template class autocal::filters::linear_kalman<float, 2, 1, 1>;

namespace {
/// Other mixture orders and variance models, through a configuration each.
template <int M, autocal::mixtures::variance_model V>
struct paper_with_mixture : autocal::configs::paper {
  using mixture = autocal::mixtures::gaussian_mixture<M, V>;
};
}  // namespace

template class autocal::calibrator<paper_with_mixture<1, autocal::mixtures::variance_model::equal>>;
template class autocal::calibrator<paper_with_mixture<8, autocal::mixtures::variance_model::unequal>>;

TEST_CASE("every shipped configuration is a valid configuration", "[instantiation]") {
  STATIC_REQUIRE(autocal::is_configuration_v<autocal::configs::paper>);
  STATIC_REQUIRE(autocal::is_configuration_v<autocal::configs::paper_float>);
  STATIC_REQUIRE(autocal::is_configuration_v<autocal::configs::general>);
  STATIC_REQUIRE(autocal::is_configuration_v<autocal::configs::general_float>);
  STATIC_REQUIRE(autocal::is_configuration_v<autocal::configs::accurate>);
  STATIC_REQUIRE(autocal::is_configuration_v<autocal::configs::accurate_float>);
  STATIC_REQUIRE(autocal::is_configuration_v<autocal::configs::gnss_free>);
  STATIC_REQUIRE(autocal::is_configuration_v<autocal::configs::gnss_free_float>);
  STATIC_REQUIRE_FALSE(autocal::is_configuration_v<int>);
  STATIC_REQUIRE(std::is_same_v<autocal::calibrator<autocal::configs::paper_float>::scalar, float>);
#ifdef AUTOCAL_HAS_CONCEPTS
  STATIC_REQUIRE(autocal::configuration<autocal::configs::accurate>);
#endif
}
