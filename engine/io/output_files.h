#pragma once
//! The output guard: every file one run writes (the mesh, the report, the
//! dumps) is declared up front, checked before any work, staged to a
//! temporary beside its target while the run goes on, and put in place at
//! the end, all together; a run that fails or is interrupted leaves every
//! target as it was.
//!
//! Checks (`OutputFiles::check`): each path is resolved through links; it is
//! refused (ConfigError, exit 78) when it is one of the run's inputs, another
//! of its outputs, a dangling link, or an existing file that is not a regular
//! file (a folder, FIFO, device); its folder must exist and be writable
//! (CannotWrite, exit 73).
//!
//! Temporaries are named `TARGET.tmp-HOST-PID-N`, created with
//! O_CREAT|O_EXCL|O_NOFOLLOW (a file or link planted at that name is never
//! written through), and removed on every exit path but SIGKILL. Those a
//! killed run left behind are removed by the next run into the folder: a
//! regular file of this user whose name says this host and a process that
//! no longer exists (the host in the name keeps a run on one node from
//! removing a live temporary of another node sharing the folder).

#include "engine/io/mesh_io.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace scales {

//! A file the run reads, named for messages ("the input mesh").
struct NamedInput {
  std::filesystem::path path;
  std::string role;
};

//! An open temporary beside a target (see above).
struct Temporary {
  int fd = -1;
  std::filesystem::path path;
};

//! Creates `target`'s temporary. \throw CannotWrite naming the target.
Temporary create_temporary(const std::filesystem::path& target);

//! Removes the stale temporaries in `folder` (see above); returns how many.
int remove_stale_temporaries(const std::filesystem::path& folder);

class OutputFiles {
public:
  //! `where` prefixes every message (e.g. "run.yaml: ").
  explicit OutputFiles(std::string where = "") : where_(std::move(where)) {}

  //! Declares an output; `role` names it in messages and in `target`/`stage`
  //! ("output.path", "--report", "--dump-sites").
  void add(const std::string& role, const std::filesystem::path& path);

  //! Resolves and checks every declared output against each other and
  //! `inputs`. \throw ConfigError, CannotWrite (see above).
  void check(const std::vector<NamedInput>& inputs);

  //! Removes stale temporaries in the folders of the outputs; returns how many.
  int remove_stale_temporaries() const;

  bool has(const std::string& role) const { return find(role) != nullptr; }
  //! The resolved path that `role` is written to (after `check`).
  const std::filesystem::path& target(const std::string& role) const;

  //! Keeps `file` (staged for `role`'s target) until it is committed.
  void stage(const std::string& role, StagedFile file);
  //! Puts every staged file in place, in the order they were declared;
  //! returns their paths. \throw CannotWrite naming the first that cannot be
  //! renamed (those before it are in place: renames in one folder do not fail
  //! for want of space, so this is a disk or permission fault).
  std::vector<std::filesystem::path> commit_all();
  //! Puts only `role`'s staged file in place (a failed run's report).
  void commit(const std::string& role);

private:
  struct Output {
    std::string role;
    std::filesystem::path requested, resolved;
    std::optional<StagedFile> staged;
  };
  const Output* find(const std::string& role) const;
  Output& get(const std::string& role);

  std::string where_;
  std::vector<Output> outputs_;
};

}  // namespace scales
