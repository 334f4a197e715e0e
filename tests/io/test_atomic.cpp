// io::WriteFileAtomic: a failed write leaves neither the final file nor a
// temporary behind; an existing file is replaced only when the write succeeds.
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include "io/io_test_util.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/mesh_io.hpp"

namespace binpick::io {
namespace {
namespace fs = std::filesystem;
using testutil::TempDir;

TEST(AtomicFile, ThrowingWriterLeavesNoFileAndNoTemporary) {
  TempDir dir;
  const std::string target = (dir.path / "out.ply").string();
  EXPECT_THROW(WriteFileAtomic(target,
                               [](std::ostream& out) {
                                 out << "half a file";
                                 throw std::runtime_error("writer failed");
                               }),
               std::runtime_error);
  EXPECT_FALSE(fs::exists(target));
  EXPECT_EQ(dir.Entries(), 0u);
}

TEST(AtomicFile, ExistingFileIsReplacedOnlyOnSuccess) {
  TempDir dir;
  const std::string target = (dir.path / "keep.txt").string();
  WriteFileAtomic(target, std::string_view("old contents"));
  EXPECT_EQ(ReadFileBytes(target), "old contents");
  EXPECT_THROW(WriteFileAtomic(target,
                               [](std::ostream& out) {
                                 out << "new but broken";
                                 throw InputError("keep.txt", "serializer gave up");
                               }),
               InputError);
  EXPECT_EQ(ReadFileBytes(target), "old contents");
  EXPECT_EQ(dir.Entries(), 1u);
  WriteFileAtomic(target, std::string_view("new contents"));
  EXPECT_EQ(ReadFileBytes(target), "new contents");
  EXPECT_EQ(dir.Entries(), 1u);
}

TEST(AtomicFile, MeshWriterFailureKeepsThePreviousFile) {
  TempDir dir;
  const std::string target = (dir.path / "m.stl").string();
  TriangleMesh good;
  good.vertices = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)};
  good.faces = {Vec3i(0, 1, 2)};
  WriteStl(target, good);
  const std::string before = ReadFileBytes(target);
  TriangleMesh bad = good;
  bad.faces.push_back(Vec3i(0, 1, 5));
  try {
    WriteStl(target, bad);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), target + ": cannot write STL: face refers to vertex 5 but there are 3 vertices");
  }
  EXPECT_EQ(ReadFileBytes(target), before);
  EXPECT_EQ(dir.Entries(), 1u);
}

TEST(AtomicFile, MissingFolderAndMissingFileAreInputErrors) {
  TempDir dir;
  const std::string missing = (dir.path / "no" / "such.ply").string();
  EXPECT_THROW(WriteFileAtomic(missing, std::string_view("x")), InputError);
  EXPECT_THROW(ReadMesh((dir.path / "absent.ply").string()), InputError);
  EXPECT_THROW(ReadMesh(dir.path.string() + "/"), InputError);
}

}  // namespace
}  // namespace binpick::io
