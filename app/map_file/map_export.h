// A map's view graph written for other tools: GraphML (graph viewers,
// NetworkX, igraph), CSV (spreadsheets, pandas) or LEMON's own LGF
// (lemon::digraphReader).  The same fields in every format (docs/MAP_FILE.md):
// per node azimuth_deg, elevation_deg, laplacian, observations, first_frame,
// last_frame, merged_into (-1, or the keeper's id); per arc source, target,
// dyaw_deg, dpitch_deg, count, length_deg.  Numbers are written so that they
// read back to the same double.
#pragma once

#include <optional>
#include <ostream>
#include <string>

#include "app/map_file/map_file.h"
#include "graph/view_graph.h"

namespace microsnap::app {

enum class ExportFormat { GraphMl, Csv, Lgf };

// "graphml", "csv" or "lgf"; nullopt for any other name.
std::optional<ExportFormat> exportFormatNamed(const std::string& name);

// The writers, each to a stream; `info` gives the graph's own attributes
// (source, created) where the format has a place for them.
void writeGraphMl(const graph::ViewGraph& g, const MapInfo& info, std::ostream& out);
void writeNodesCsv(const graph::ViewGraph& g, std::ostream& out);
void writeArcsCsv(const graph::ViewGraph& g, std::ostream& out);
void writeLgf(const graph::ViewGraph& g, const MapInfo& info, std::ostream& out);

// Writes `g` to `path` (for Csv a folder, made if missing, that receives
// nodes.csv and arcs.csv).  An existing target is refused unless `replace`:
// a file for GraphML and LGF, for CSV a folder that holds anything.  Each
// file is written beside its name and renamed over it once whole, so a
// failed export leaves no half file.  Throws MapError naming the path.
void exportMap(const graph::ViewGraph& g, const MapInfo& info, ExportFormat format,
               const std::string& path, bool replace);

}  // namespace microsnap::app
