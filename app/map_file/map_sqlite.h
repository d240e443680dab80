// What the map file's readers and writers share (inside app/map_file/ only):
// SQLite handles that close themselves, and statements that throw MapError
// naming the file.
#pragma once

#include <sqlite3.h>

#include <bit>
#include <memory>
#include <string>

#include "app/map_file/map_file.h"

namespace microsnap::app::map_sqlite {

// The blobs are the machine's bytes, which the format says are little-endian.
static_assert(std::endian::native == std::endian::little, "map files are little-endian");

struct CloseDb {
  void operator()(sqlite3* db) const { sqlite3_close(db); }
};
using Db = std::unique_ptr<sqlite3, CloseDb>;
struct Finalize {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Statement = std::unique_ptr<sqlite3_stmt, Finalize>;

[[noreturn]] inline void fail(const std::string& path, const std::string& what) {
  throw MapError("map '" + path + "': " + what);
}

inline std::string sqliteError(sqlite3* db) {
  return db ? sqlite3_errmsg(db) : "out of memory";
}

inline void exec(sqlite3* db, const std::string& path, const char* sql) {
  char* error = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &error) != SQLITE_OK) {
    const std::string why = error ? error : sqliteError(db);
    sqlite3_free(error);
    fail(path, why);
  }
}

inline Statement prepare(sqlite3* db, const std::string& path, const char* sql) {
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db, sql, -1, &s, nullptr) != SQLITE_OK) {
    const std::string why = sqliteError(db);
    fail(path, why + (why.find("no such") != std::string::npos ? " (not a microsnap map?)" : ""));
  }
  return Statement(s);
}

inline void stepDone(sqlite3* db, sqlite3_stmt* s, const std::string& path) {
  if (sqlite3_step(s) != SQLITE_DONE) fail(path, sqliteError(db));
  sqlite3_reset(s);
  sqlite3_clear_bindings(s);
}

// A blob column's bytes (nullptr for none), and whether it is a blob at all.
struct Blob {
  const void* data = nullptr;
  std::size_t bytes = 0;
  bool isBlob = false;
};
inline Blob blobAt(sqlite3_stmt* row, int column) {
  Blob b;
  b.isBlob = sqlite3_column_type(row, column) == SQLITE_BLOB;
  b.data = sqlite3_column_blob(row, column);
  b.bytes = static_cast<std::size_t>(sqlite3_column_bytes(row, column));
  return b;
}

// The highest id of a table whose ids run 0, 1, 2, ..., plus one: how many
// rows it holds, found without reading them (0 for an empty table).
inline std::int64_t rowsByMaxId(sqlite3* db, const std::string& path, const char* sql) {
  const Statement q = prepare(db, path, sql);
  if (sqlite3_step(q.get()) != SQLITE_ROW) fail(path, sqliteError(db));
  return sqlite3_column_type(q.get(), 0) == SQLITE_NULL ? 0 : sqlite3_column_int64(q.get(), 0) + 1;
}

}  // namespace microsnap::app::map_sqlite
