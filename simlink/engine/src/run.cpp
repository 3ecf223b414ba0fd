#include "furrow/dem/run.hpp"
#include "furrow/dem/snapshots.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include "furrow/common/error.hpp"
#include "furrow/common/progress.hpp"
#include "furrow/h5/h5.hpp"

namespace furrow::simlink {

nlohmann::json RunSummary::to_json() const {
  return {{"steps", steps},
          {"total_steps", total_steps},
          {"time_step_s", time_step_s},
          {"stable_time_step_s", stable_time_step_s},
          {"simulated_time_s", simulated_time_s},
          {"particles", particles},
          {"contacts", {{"sphere_sphere", sphere_contacts}, {"boundary", boundary_contacts}}},
          {"bonds",
           {{"total", bonds_total},
            {"intact", bonds.intact},
            {"broken_tensile", bonds.broken_tensile},
            {"broken_shear", bonds.broken_shear}}},
          {"wall_time_s", wall_time_s},
          {"particle_steps_per_s", particle_steps_per_s},
          {"threads", threads},
          {"bond_kernel", BondSet::kernel()}};
}

namespace {

// Series sampled during the run, kept in memory and written once at the end.
struct Series {
  std::vector<double> time;
  std::map<std::string, std::vector<double>> particle;  // "id/field" -> n x 3
  std::vector<std::vector<double>> boundary;            // per wall then mesh: n x 9 (force, moment, offset)
  std::vector<std::int64_t> bonds;                      // n x 3
  std::vector<std::int64_t> contacts;                   // n x 2
  std::vector<double> energy;                           // n x 3

  void sample(const World& w, const RecordSpec& r) {
    time.push_back(w.time());
    for (auto id : r.particle_ids)
      for (const auto& f : r.particle_fields) {
        const Vec3 v = f == "position" ? w.sphere(id).position
                       : f == "velocity" ? w.sphere(id).velocity
                       : f == "angular_velocity" ? w.sphere(id).angular_velocity
                       : f == "force" ? w.sphere(id).force
                                      : w.sphere(id).torque;
        auto& s = particle[std::to_string(id) + "/" + f];
        s.insert(s.end(), {v.x, v.y, v.z});
      }
    if (r.boundaries) {
      boundary.resize(w.boundaries().num_walls() + w.boundaries().num_meshes());
      auto put = [](std::vector<double>& s, const BoundaryLoad& l, Vec3 o) {
        s.insert(s.end(), {l.force.x, l.force.y, l.force.z, l.moment.x, l.moment.y, l.moment.z, o.x, o.y, o.z});
      };
      for (std::size_t k = 0; k < w.boundaries().num_walls(); ++k) put(boundary[k], w.boundaries().wall_load(int(k)), w.boundaries().wall_offset(int(k)));
      for (std::size_t k = 0; k < w.boundaries().num_meshes(); ++k)
        put(boundary[w.boundaries().num_walls() + k], w.boundaries().mesh_load(int(k)), w.boundaries().mesh_offset(int(k)));
    }
    if (r.bonds) {
      const auto c = w.bonds().counts();
      bonds.insert(bonds.end(), {std::int64_t(c.intact), std::int64_t(c.broken_tensile), std::int64_t(c.broken_shear)});
    }
    if (r.contacts)
      contacts.insert(contacts.end(), {std::int64_t(w.contacts().spheres), std::int64_t(w.contacts().boundaries)});
    if (r.energy) energy.insert(energy.end(), {kinetic_energy(w), elastic_energy(w), potential_energy(w)});
  }
};

std::vector<double> columns(const std::vector<double>& v, std::size_t stride, std::size_t from) {
  std::vector<double> out;
  for (std::size_t k = 0; k + stride <= v.size(); k += stride) out.insert(out.end(), v.begin() + k + from, v.begin() + k + from + 3);
  return out;
}

std::string boundary_name(const World& w, std::size_t k) {
  return k < w.boundaries().num_walls() ? w.boundaries().wall(int(k)).name : w.boundaries().mesh(int(k - w.boundaries().num_walls())).name;
}

void write_series(const h5::Group& root, const World& w, const RecordSpec& r, const Series& s) {
  const auto g = root.create_group("series");
  const hsize_t n = s.time.size();
  g.write("time_s", s.time);
  if (!s.particle.empty()) {
    const auto pg = g.create_group("particles");
    for (auto id : r.particle_ids) {
      const auto ig = pg.create_group(std::to_string(id));
      for (const auto& f : r.particle_fields) ig.write(f, s.particle.at(std::to_string(id) + "/" + f), {n, 3});
    }
  }
  if (r.boundaries && !s.boundary.empty()) {
    const auto wg = g.create_group("walls"), mg = g.create_group("meshes");
    for (std::size_t k = 0; k < s.boundary.size(); ++k) {
      const auto bg = (k < w.boundaries().num_walls() ? wg : mg).create_group(boundary_name(w, k));
      bg.write("force_n", columns(s.boundary[k], 9, 0), {n, 3});
      bg.write("moment_nm", columns(s.boundary[k], 9, 3), {n, 3});
      bg.write("offset_m", columns(s.boundary[k], 9, 6), {n, 3});
    }
  }
  if (r.bonds) g.write("bonds", s.bonds, {n, 3});
  if (r.contacts) g.write("contacts", s.contacts, {n, 2});
  if (r.energy) g.write("energy_j", s.energy, {n, 3});
}

void write_csv(const std::filesystem::path& dir, const World& w, const RecordSpec& r, const Series& s) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create the CSV folder: " + ec.message());
  auto open = [&](const char* name) {
    std::ofstream f(dir / name);
    if (!f) throw Error((dir / name).string() + ": cannot open for writing");
    f.precision(17);
    return f;
  };
  const std::size_t n = s.time.size();
  if (!r.particle_ids.empty() && !r.particle_fields.empty()) {
    auto f = open("particles.csv");
    f << "time_s,id";
    for (const auto& fl : r.particle_fields) f << ',' << fl << "_x," << fl << "_y," << fl << "_z";
    f << '\n';
    for (std::size_t k = 0; k < n; ++k)
      for (auto id : r.particle_ids) {
        f << s.time[k] << ',' << id;
        for (const auto& fl : r.particle_fields) {
          const auto& v = s.particle.at(std::to_string(id) + "/" + fl);
          f << ',' << v[3 * k] << ',' << v[3 * k + 1] << ',' << v[3 * k + 2];
        }
        f << '\n';
      }
  }
  if (r.boundaries && !s.boundary.empty()) {
    auto f = open("boundaries.csv");
    f << "time_s,name,kind,force_x_n,force_y_n,force_z_n,moment_x_nm,moment_y_nm,moment_z_nm,offset_x_m,offset_y_m,offset_z_m\n";
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t b = 0; b < s.boundary.size(); ++b) {
        f << s.time[k] << ',' << boundary_name(w, b) << ',' << (b < w.boundaries().num_walls() ? "wall" : "mesh");
        for (int c = 0; c < 9; ++c) f << ',' << s.boundary[b][9 * k + c];
        f << '\n';
      }
  }
  if (r.bonds) {
    auto f = open("bonds.csv");
    f << "time_s,intact,broken_tensile,broken_shear\n";
    for (std::size_t k = 0; k < n; ++k)
      f << s.time[k] << ',' << s.bonds[3 * k] << ',' << s.bonds[3 * k + 1] << ',' << s.bonds[3 * k + 2] << '\n';
  }
  if (r.contacts) {
    auto f = open("contacts.csv");
    f << "time_s,sphere_sphere,boundary\n";
    for (std::size_t k = 0; k < n; ++k) f << s.time[k] << ',' << s.contacts[2 * k] << ',' << s.contacts[2 * k + 1] << '\n';
  }
  if (r.energy) {
    auto f = open("energy.csv");
    f << "time_s,kinetic_j,elastic_j,potential_j\n";
    for (std::size_t k = 0; k < n; ++k)
      f << s.time[k] << ',' << s.energy[3 * k] << ',' << s.energy[3 * k + 1] << ',' << s.energy[3 * k + 2] << '\n';
  }
}

void write_checkpoint_file(const std::filesystem::path& file, const World& w, const std::string& scene_name) {
  // Write to a temporary name and rename, so a crash never leaves a half checkpoint.
  const auto tmp = std::filesystem::path(file.string() + ".tmp");
  {
    h5::File f(tmp, h5::File::Mode::create_truncate);
    const auto g = f.root().create_group("checkpoint");
    g.set_attr("scene", scene_name);
    w.save_checkpoint(g);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw Error(file.string() + ": cannot write the checkpoint: " + ec.message());
}

}  // namespace

SnapshotEntry write_snapshot(const h5::Group& snaps, std::size_t index, const World& w) {
  char name[32];
  std::snprintf(name, sizeof name, "%06zu", index);
  const auto g = snaps.create_group(name);
  const auto& p = w.particles();
  const std::size_t n = p.size();
  SnapshotEntry e{w.time(), n, w.bonds().size(), {}};
  std::vector<double> pos(3 * n), vel(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    pos[3 * i] = p.x[i]; pos[3 * i + 1] = p.y[i]; pos[3 * i + 2] = p.z[i];
    vel[3 * i] = p.vx[i]; vel[3 * i + 1] = p.vy[i]; vel[3 * i + 2] = p.vz[i];
  }
  g.write("position", pos, {hsize_t(n), 3});
  g.write("velocity", vel, {hsize_t(n), 3});
  g.write("radius", p.radius);
  g.write("id", p.id);
  // Bonds, in the order they were added: a broken one stays, as a line between its spheres
  // coloured by how it broke, and counts on both of them.
  std::vector<std::int32_t> ends(2 * e.bonds), broken(n, 0);
  std::vector<std::uint8_t> state(e.bonds);
  for (std::size_t b = 0; b < e.bonds; ++b) {
    const auto [i, j] = w.bonds().particles_of(b);
    ends[2 * b] = i;
    ends[2 * b + 1] = j;
    state[b] = static_cast<std::uint8_t>(w.bonds().state_of(b));
    if (state[b] != 0) {
      ++broken[std::size_t(i)];
      ++broken[std::size_t(j)];
    }
  }
  g.write("bonds_broken", broken);
  const auto bg = g.create_group("bonds");
  bg.write("particles", ends, {hsize_t(e.bonds), 2});
  bg.write("state", state);
  bg.set_units({{"particles", "1"}, {"state", "1"}});
  // Meshes where they are now: their triangles at time 0 moved by the mesh's offset.
  for (std::size_t m = 0; m < w.boundaries().num_meshes(); ++m) {
    const auto& mesh = w.boundaries().mesh(int(m));
    const Vec3 off = w.boundaries().mesh_offset(int(m));
    const std::size_t t = mesh.triangles.size();
    std::vector<double> v(9 * t);
    std::vector<std::int32_t> tri(3 * t);
    for (std::size_t k = 0; k < t; ++k) {
      const Vec3* corners[3] = {&mesh.triangles[k].a, &mesh.triangles[k].b, &mesh.triangles[k].c};
      for (int c = 0; c < 3; ++c) {
        v[9 * k + 3 * c] = corners[c]->x + off.x;
        v[9 * k + 3 * c + 1] = corners[c]->y + off.y;
        v[9 * k + 3 * c + 2] = corners[c]->z + off.z;
        tri[3 * k + c] = static_cast<std::int32_t>(3 * k + std::size_t(c));
      }
    }
    const auto mg = g.create_group("mesh_" + std::to_string(m));
    mg.write("vertices", v, {hsize_t(3 * t), 3});
    mg.write("triangles", tri, {hsize_t(t), 3});
    mg.set_units({{"vertices", "m"}, {"triangles", "1"}});
    mg.set_attr("name", mesh.name);
    e.meshes.emplace_back(mesh.name.empty() ? "mesh " + std::to_string(m) : mesh.name, t);
  }
  g.set_units({{"position", "m"}, {"velocity", "m s-1"}, {"radius", "m"}, {"id", "1"}, {"bonds_broken", "1"}});
  g.set_attr("time_s", w.time());
  g.set_attr("step", std::int64_t(w.steps_done()));
  return e;
}

namespace {
// One HDF5 DataItem of the XDMF.
std::string data_item(const std::string& dims, const char* type, int precision, const std::string& path) {
  return "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + type + "\" Precision=\"" + std::to_string(precision) +
         "\" Format=\"HDF\">" + path + "</DataItem>";
}
std::string xml_escaped(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}
}  // namespace

void write_xdmf(const std::filesystem::path& xdmf, const std::string& h5name, const std::vector<SnapshotEntry>& snaps) {
  std::ofstream f(xdmf);
  if (!f) throw Error(xdmf.string() + ": cannot open for writing");
  f << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
       "  <Grid Name=\"pass\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  f.precision(17);
  for (std::size_t k = 0; k < snaps.size(); ++k) {
    const auto& e = snaps[k];
    char name[32];
    std::snprintf(name, sizeof name, "%06zu", k);
    const std::string path = h5name + ":/snapshots/" + name;
    const std::string n = std::to_string(e.particles), m = std::to_string(e.bonds);
    const std::string positions = data_item(n + " 3", "Float", 8, path + "/position");
    f << "   <Grid Name=\"s" << name << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "    <Time Value=\"" << e.time_s << "\"/>\n"
      << "    <Grid Name=\"particles\" GridType=\"Uniform\">\n"
      << "     <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" NodesPerElement=\"1\"/>\n"
      << "     <Geometry GeometryType=\"XYZ\">" << positions << "</Geometry>\n"
      << "     <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">"
      << data_item(n, "Float", 8, path + "/radius") << "</Attribute>\n"
      << "     <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">"
      << data_item(n + " 3", "Float", 8, path + "/velocity") << "</Attribute>\n"
      << "     <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">" << data_item(n, "Int", 8, path + "/id")
      << "</Attribute>\n"
      << "     <Attribute Name=\"bonds_broken\" AttributeType=\"Scalar\" Center=\"Node\">"
      << data_item(n, "Int", 4, path + "/bonds_broken") << "</Attribute>\n"
      << "    </Grid>\n";
    if (e.bonds > 0)
      f << "    <Grid Name=\"bonds\" GridType=\"Uniform\">\n"
        << "     <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << m << "\" NodesPerElement=\"2\">"
        << data_item(m + " 2", "Int", 4, path + "/bonds/particles") << "</Topology>\n"
        << "     <Geometry GeometryType=\"XYZ\">" << positions << "</Geometry>\n"
        << "     <Attribute Name=\"bond_state\" AttributeType=\"Scalar\" Center=\"Cell\">"
        << data_item(m, "UChar", 1, path + "/bonds/state") << "</Attribute>\n"
        << "    </Grid>\n";
    for (std::size_t q = 0; q < e.meshes.size(); ++q) {
      const std::string t = std::to_string(e.meshes[q].second), mp = path + "/mesh_" + std::to_string(q);
      f << "    <Grid Name=\"" << xml_escaped(e.meshes[q].first) << "\" GridType=\"Uniform\">\n"
        << "     <Topology TopologyType=\"Triangle\" NumberOfElements=\"" << t << "\">"
        << data_item(t + " 3", "Int", 4, mp + "/triangles") << "</Topology>\n"
        << "     <Geometry GeometryType=\"XYZ\">"
        << data_item(std::to_string(3 * e.meshes[q].second) + " 3", "Float", 8, mp + "/vertices") << "</Geometry>\n"
        << "    </Grid>\n";
    }
    f << "   </Grid>\n";
  }
  f << "  </Grid>\n </Domain>\n</Xdmf>\n";
}

RunSummary run_scene(Scene& sc, const RunOptions& opt) {
  World& w = sc.world;
  if (opt.threads < 0) throw Error("--threads must be >= 1");
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  for (const auto& m : sc.warnings) std::fprintf(stderr, "furrow: warning: %s\n", m.c_str());
  if (opt.restart) {
    h5::File f(*opt.restart, h5::File::Mode::read_only);
    const auto root = f.root();
    if (!root.exists("checkpoint")) throw Error(opt.restart->string() + ": no /checkpoint group (not a furrow checkpoint or result file)");
    w.load_checkpoint(root.open_group("checkpoint"));
  }
  const double dt = w.time_step();
  const std::int64_t total = std::int64_t(std::llround(sc.duration_s / dt));
  const std::int64_t first = w.steps_done();
  if (first > total)
    throw Error("the restart point (step " + std::to_string(first) + ") is past the scene's duration (" +
                std::to_string(total) + " steps)");
  const auto every = [&](double interval, std::int64_t fallback) {
    return interval > 0 ? std::max<std::int64_t>(1, std::llround(interval / dt)) : fallback;
  };
  const std::int64_t rec_every = every(sc.record.interval_s, std::max<std::int64_t>(1, total / 100));
  const std::int64_t snap_every = every(sc.record.snapshot_interval_s, 0);
  const std::int64_t ckpt_every = every(sc.checkpoint.interval_s, 0);

  h5::File out(opt.out, h5::File::Mode::create_truncate);
  const auto root = out.root();
  root.set_attr("format", std::string("furrow-dem-result"));
  root.set_attr("format_version", std::int64_t(1));
  root.set_attr("scene", sc.name);
  root.set_attr("time_step_s", dt);
  root.set_attr("stable_time_step_s", sc.stable_time_step_s);
  std::optional<h5::Group> snaps;
  std::vector<SnapshotEntry> snap_index;
  if (snap_every > 0) snaps.emplace(root.create_group("snapshots"));

  Series series;
  w.step(0);  // sets up neighbour lists and the first forces
  if (first % rec_every == 0) series.sample(w, sc.record);
  if (snaps && first % snap_every == 0) {
    snap_index.push_back(write_snapshot(*snaps, snap_index.size(), w));
  }
  std::optional<ProgressBar> bar;
  if (opt.progress && total > first) bar.emplace("dem " + sc.name, double(total - first));
  const auto t0 = std::chrono::steady_clock::now();
  for (std::int64_t s = first + 1; s <= total; ++s) {
    w.step(1);
    if (s % rec_every == 0) series.sample(w, sc.record);
    if (snaps && s % snap_every == 0) {
      snap_index.push_back(write_snapshot(*snaps, snap_index.size(), w));
    }
    if (ckpt_every > 0 && s % ckpt_every == 0) write_checkpoint_file(sc.checkpoint.file, w, sc.name);
    if (bar && (s & 63) == 0) bar->update(double(s - first));
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (bar) bar->finish();

  write_series(root, w, sc.record, series);
  {
    const auto g = root.create_group("checkpoint");
    g.set_attr("scene", sc.name);
    w.save_checkpoint(g);
  }
  if (opt.csv_dir) write_csv(*opt.csv_dir, w, sc.record, series);
  if (snaps) {
    auto xdmf = opt.out;
    xdmf.replace_extension(".xdmf");
    write_xdmf(xdmf, opt.out.filename().string(), snap_index);
  }

  RunSummary r;
  r.steps = total - first;
  r.total_steps = total;
  r.time_step_s = dt;
  r.stable_time_step_s = sc.stable_time_step_s;
  r.simulated_time_s = w.time();
  r.particles = w.num_particles();
  r.sphere_contacts = w.contacts().spheres;
  r.boundary_contacts = w.contacts().boundaries;
  r.bonds = w.bonds().counts();
  r.bonds_total = w.bonds().size();
  r.wall_time_s = wall;
  r.particle_steps_per_s = wall > 0 ? double(r.steps) * double(r.particles) / wall : 0;
  r.threads = omp_get_max_threads();
  root.set_attr("summary_json", r.to_json().dump());
  return r;
}

}  // namespace furrow::simlink
