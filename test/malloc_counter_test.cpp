// The heap counter behind every *_alloc_test (test/malloc_counter.hpp) sees
// each allocation function it promises to, in plain and sanitizer builds;
// otherwise an "allocates nothing" test could pass by not looking.
#include <gtest/gtest.h>

#include <malloc.h>

#include <cstdio>
#include <cstdlib>
#include <new>
#include <thread>
#include <vector>

#include "malloc_counter.hpp"

namespace {

// volatile: the compiler may not drop an allocation whose result it can see is unused.
void* volatile sink;

TEST(MallocCounter, CountsTheCFunctions) {
  std::printf("counting through: %s\n", malloc_counter::mode());  // before: stdout's buffer is allocated once
  std::fflush(stdout);
  malloc_counter::Scope heap;
  sink = std::malloc(24);
  std::free(sink);
  sink = std::calloc(3, 8);
  std::free(sink);
  sink = std::aligned_alloc(64, 128);
  std::free(sink);
  sink = memalign(32, 40);
  std::free(sink);
  void* p = nullptr;
  EXPECT_EQ(posix_memalign(&p, 64, 100), 0);
  std::free(p);
  sink = valloc(16);
  std::free(sink);
  heap.stop();
  EXPECT_EQ(heap.allocations(), malloc_counter::counts_aligned_c_allocations ? 6 : 2);
  EXPECT_EQ(heap.frees(), 6);
}

TEST(MallocCounter, CountsRealloc) {
  void* volatile p = std::malloc(8);
  malloc_counter::Scope heap;
  p = std::realloc(p, 1 << 20);  // too large to grow in place
  sink = reallocarray(nullptr, 4, 8);
  heap.stop();
  std::free(sink);
  std::free(p);
  // Interposed: one call each. Sanitizer hooks: a moving realloc is a new
  // block plus the old one freed.
  EXPECT_EQ(heap.allocations(), 2);
  EXPECT_LE(heap.frees(), 1);
}

TEST(MallocCounter, CountsEveryOperatorNewAndDelete) {
  struct alignas(64) Wide {
    char bytes[64];
  };
  malloc_counter::Scope heap;
  int* volatile a = new int(1);
  delete a;
  int* volatile b = new int[5];
  delete[] b;
  Wide* volatile c = new Wide;  // aligned new (C++17)
  delete c;
  Wide* volatile d = new Wide[2];
  delete[] d;
  int* volatile e = new (std::nothrow) int(2);
  delete e;
  heap.stop();
  EXPECT_EQ(heap.allocations(), 5);
  EXPECT_EQ(heap.frees(), 5);
}

TEST(MallocCounter, CountsLibraryContainersAndOtherThreads) {
  malloc_counter::Scope heap;
  std::thread worker([] {
    std::vector<double> v(100);
    sink = v.data();
  });
  worker.join();
  const long seen = heap.calls();
  heap.stop();
  EXPECT_GE(seen, 2);  // at least the worker's vector and its release
}

TEST(MallocCounter, NothingOutsideAScopeAndFreeOfNullIsNoCall) {
  sink = std::malloc(8);
  std::free(sink);
  malloc_counter::Scope heap;
  EXPECT_EQ(heap.calls(), 0);
  std::free(nullptr);
  delete static_cast<int*>(nullptr);
  EXPECT_EQ(heap.calls(), 0);
  heap.stop();
  sink = std::malloc(8);
  std::free(sink);
  EXPECT_EQ(heap.calls(), 0);
}

}  // namespace
