// SPDX-License-Identifier: Apache-2.0
// One include, named by the build (tests/CMakeLists.txt, "layering:"): it compiles exactly where
// the module that makes it may see the header.
#include CPC_LAYERING_HEADER
