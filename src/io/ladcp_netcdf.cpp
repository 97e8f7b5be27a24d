#include "compasscal/io/ladcp_netcdf.h"
#include "compasscal/io/netcdf_lock.h"

#include <cmath>
#include <limits>
#include <netcdf>
#include <stdexcept>

#include "compasscal/io/atomic_file.h"

namespace compasscal {

using namespace netCDF;

void writeLadcpNetcdf(const LadcpStationFile& data, const std::string& path) {
  const LadcpCast& c = data.cast;
  const std::string tmp = temporaryPathFor(path);
  const NetcdfLock netcdf_lock;
  try {
    NcFile f(tmp, NcFile::replace, NcFile::nc4);
    const NcDim dt = f.addDim("time", c.ensembles());
    const NcDim db = f.addDim("bin", c.bins());
    f.putAtt("Conventions", "CF-1.8");
    f.putAtt("compasscal_layout", "ladcp-ensembles-1");
    f.putAtt("title", "LADCP ensembles of one cast (compasscal)");
    f.putAtt("station", NcType::nc_INT, data.station);
    f.putAtt("head", c.head);
    f.putAtt("looks_down", NcType::nc_INT, c.looks_down ? 1 : 0);
    f.putAtt("source", c.source);
    f.putAtt("velocity_reference",
             "water velocity relative to the package; earth coordinates computed "
             "with the measured heading; magnetic north (declination not applied)");
    auto var1 = [&](const char* name, const std::vector<double>& v, const char* units,
                    const char* long_name) {
      NcVar x = f.addVar(name, ncDouble, dt);
      x.putAtt("units", units);
      x.putAtt("long_name", long_name);
      x.putVar(v.data());
    };
    var1("time", c.time, "seconds since 1970-01-01 00:00:00 UTC", "ensemble time");
    var1("depth", c.depth, "m", "package depth, positive down");
    var1("heading", c.heading, "degree",
         "measured heading, clockwise from magnetic north");
    var1("pitch", c.pitch, "degree", "pitch");
    var1("roll", c.roll, "degree", "roll");
    NcVar bd = f.addVar("bin_distance", ncDouble, db);
    bd.putAtt("units", "m");
    bd.putAtt("long_name", "vertical distance of the bin centre from the transducer");
    bd.putVar(c.bin_distance.data());
    const float nanf = std::numeric_limits<float>::quiet_NaN();
    auto var2 = [&](const char* name, const std::vector<double>& v, const char* ln) {
      NcVar x = f.addVar(name, ncFloat, {dt, db});
      x.setFill(true, nanf);
      x.putAtt("units", "m s-1");
      x.putAtt("long_name", ln);
      std::vector<float> fv(v.begin(), v.end());
      if (!fv.empty()) x.putVar(fv.data());
    };
    var2("u", c.u, "eastward water velocity relative to the package (magnetic east)");
    var2("v", c.v, "northward water velocity relative to the package (magnetic north)");
    var2("w", c.w, "upward water velocity relative to the package");
  } catch (const exceptions::NcException& e) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot write netCDF: " + e.what());
  }
  commitTemporary(tmp, path);
}

LadcpStationFile readLadcpNetcdf(const std::string& path) {
  LadcpStationFile out;
  std::string where = "opening";
  const NetcdfLock netcdf_lock;
  try {
    NcFile f(path, NcFile::read);
    LadcpCast& c = out.cast;
    where = "dimension time";
    const std::size_t J = f.getDim("time").getSize();
    where = "dimension bin";
    const std::size_t B = f.getDim("bin").getSize();
    auto need = [&](const char* name) {
      NcVar v = f.getVar(name);
      if (v.isNull()) throw std::runtime_error(path + ": missing variable '" + std::string(name) + "'");
      return v;
    };
    auto read1 = [&](const char* name, std::size_t n, std::vector<double>* dst) {
      where = std::string("variable ") + name;
      dst->resize(n);
      if (n) need(name).getVar(dst->data());
    };
    read1("time", J, &c.time);
    read1("depth", J, &c.depth);
    read1("heading", J, &c.heading);
    read1("pitch", J, &c.pitch);
    read1("roll", J, &c.roll);
    read1("bin_distance", B, &c.bin_distance);
    for (auto [name, dst] : {std::pair<const char*, std::vector<double>*>{"u", &c.u},
                             {"v", &c.v}, {"w", &c.w}}) {
      where = std::string("variable ") + name;
      std::vector<float> fv(J * B);
      if (J && B) need(name).getVar(fv.data());
      dst->assign(fv.begin(), fv.end());
    }
    where = "attribute station";
    NcGroupAtt st = f.getAtt("station");
    if (st.isNull()) throw std::runtime_error(path + ": missing global attribute 'station'");
    st.getValues(&out.station);
    NcGroupAtt hd = f.getAtt("head");
    if (!hd.isNull()) hd.getValues(c.head);
    NcGroupAtt ld = f.getAtt("looks_down");
    int looks = 1;
    if (!ld.isNull()) ld.getValues(&looks);
    c.looks_down = looks != 0;
    c.source = path;
  } catch (const exceptions::NcException& e) {
    throw std::runtime_error(path + ": cannot read LADCP netCDF (" + where + "): " + e.what());
  }
  return out;
}

}  // namespace compasscal
