// ReservedArray: grows in place, holds little beyond its size, refuses past its reservation.

#include <gtest/gtest.h>

#include <cstdint>
#include <new>

#include "common/util/reserved_array.hpp"

namespace fovea::common {
namespace {

struct Item {
    std::uint32_t a = 0;
    double b = 0;
};

TEST(ReservedArray, GrowsWithoutMovingAndKeepsWhatWasWritten) {
    ReservedArray<Item> array(std::size_t{1} << 24);
    EXPECT_EQ(array.memory_bytes(), 0u);
    array.emplace_back();
    const Item* first = array.data();
    for (std::uint32_t i = 1; i < 1'000'000; ++i) {
        Item& item = array.emplace_back();
        EXPECT_EQ(item.a, 0u);
        item = {i, 0.5 * i};
    }
    EXPECT_EQ(array.data(), first);
    EXPECT_EQ(array.size(), 1'000'000u);
    for (std::uint32_t i = 1; i < 1'000'000; ++i) {
        ASSERT_EQ(array[i].a, i);
        ASSERT_EQ(array[i].b, 0.5 * i);
    }
    EXPECT_GE(array.memory_bytes(), array.size() * sizeof(Item));
    EXPECT_LE(array.memory_bytes(), array.size() * sizeof(Item) + (std::size_t{8} << 20));
}

TEST(ReservedArray, ASmallArrayCommitsLittle) {
    ReservedArray<Item> array(std::size_t{1} << 28);  // 4 GiB of address space, nothing behind it
    for (int i = 0; i < 100; ++i) array.emplace_back();
    EXPECT_LE(array.memory_bytes(), std::size_t{64} << 10);
}

TEST(ReservedArray, RefusesToGrowPastItsReservation) {
    ReservedArray<std::uint32_t> array(3);
    for (int i = 0; i < 3; ++i) array.emplace_back() = 7;
    EXPECT_THROW(array.emplace_back(), std::bad_alloc);
    EXPECT_EQ(array.size(), 3u);
    EXPECT_THROW(ReservedArray<Item>(static_cast<std::size_t>(-1) / 4), std::bad_alloc);
}

TEST(ReservedArray, CopiesAndMovesHoldTheSameElements) {
    ReservedArray<std::uint32_t> array(1000);
    for (std::uint32_t i = 0; i < 500; ++i) array.emplace_back() = i * i;
    ReservedArray<std::uint32_t> copy(array);
    copy[0] = 99;
    EXPECT_EQ(array[0], 0u);
    ReservedArray<std::uint32_t> moved(std::move(array));
    ASSERT_EQ(moved.size(), 500u);
    ASSERT_EQ(copy.size(), 500u);
    for (std::uint32_t i = 1; i < 500; ++i) {
        ASSERT_EQ(moved[i], i * i);
        ASSERT_EQ(copy[i], i * i);
    }
    ReservedArray<std::uint32_t> assigned;
    assigned = copy;
    EXPECT_EQ(assigned[0], 99u);
    EXPECT_EQ(assigned.max_size(), 1000u);
}

}  // namespace
}  // namespace fovea::common
