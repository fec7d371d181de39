// bedload-liggghts: LIGGGHTS 3.8 with the fluid forcing of the bed-load model compiled in.
//
// The drag of Gotoh & Sakai (2000), eqs. 1, 2, 4, under the tabulated log-law flow felt
// over a grain's exposed frontal disk, with Nezu's turbulence (eqs. 14-18) held for a
// renewal time, as the bedload package's native model computes it: the same table, the
// same linear interpolation, the same order of operations and the same counter-based
// normal deviates (draw k of grain i depends on the seed, i and k only), so the forcing
// does not depend on the number of MPI ranks.
//
// It also starts each run as the native model's leapfrog (fix style bedload/leapfrog).
//
// The program is LIGGGHTS' own main with one addition: before the input is read it adds
// the fix styles "bedload/fluid" and "bedload/leapfrog" to the library's table of fix
// styles. Build it against
// Debian's libliggghts-dev (headers in /usr/include/liggghts):
//
//   mpicxx -O2 -ffp-contract=off -I/usr/include/liggghts bedload_liggghts.cpp \
//       -lliggghts -o bedload-liggghts
//
// (-ffp-contract=off: no fused multiply-adds, so the arithmetic rounds as the native
// model's does.) Run it as liggghts: bedload-liggghts -in in.bedload.liggghts
//
// fix ID group bedload/fluid drag C_QUAD C_LIN [flow FILE Y_LO DY Y0]
//                                              [turbulence KEY START DT]
//   drag: F = (C_QUAD |u_r| + C_LIN) u_r, u_r = (U_e + u' - v_x, v' - v_y) (eqs. 1, 4),
//         with C_QUAD = 1/2 rho A2 d^2 C_Dinf and C_LIN = 1/2 rho A2 d^2 24 nu / d;
//         without `flow` the water is still (u_r = -v).
//   flow: the flow table FILE (rows y, U_e, s_u phi, s_v phi, gamma, sqrt(1 - gamma^2),
//         renewal time; lines starting with # are comments) on the grid Y_LO + k DY of
//         the flow elevation y - Y0; clamped at both ends.
//   turbulence: u' = s_u phi xi, v' = s_v phi (-gamma xi + sqrt(1 - gamma^2) zeta); a
//         grain draws (xi, zeta) anew once t = (step - START) DT reaches its renewal
//         time; KEY is the run's 64-bit generator key.
// The force is evaluated in post_force, where velocity Verlet holds the positions at t
// and the velocities at t - dt/2: the point of the step where the native model's
// leapfrog evaluates it. Per-atom output (f_ID[1], f_ID[2]): the fluid force of the
// previous step, the one that moved the grain to where a frame finds it.
//
// fix ID group bedload/leapfrog   (defined after every other force, before each run)
//   The native model's leapfrog from velocity Verlet. A run starts at the half-step
//   velocities (the scene's v(-dt/2), then those this fix leaves at the end of a run:
//   the velocity and spin moved back by half a step of the run's last forces and
//   torques), its setup evaluates the forces there, and this fix doubles them, so the
//   first half kick is a whole leapfrog kick. Nothing is done at the steps between.

#include <mpi.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "input.h"
#include "lammps.h"
#include "memory.h"
#include "modify.h"
#include "update.h"

using namespace LAMMPS_NS;

namespace {

// per-atom columns: the fluid force shown (last step's) and the current one, the held
// draw (xi, zeta), the time of its renewal, the number of draws made
enum { SHOWN_X, SHOWN_Y, FORCE_X, FORCE_Y, XI, ZETA, T_NEXT, DRAWS, NCOLUMNS };
// flow table columns, after the elevation
enum { U_E, SU_PHI, SV_PHI, GAMMA, ROOT_1MG2, RENEWAL, NFLOW };

const uint64_t GOLDEN = 0x9E3779B97F4A7C15ULL;  // 2^64 / phi: the splitmix64 increment
const uint64_t STREAM = 0xD1B54A32D192ED03ULL;  // separates the grains' streams

uint64_t mix(uint64_t z) {  // splitmix64's finaliser
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double uniform(uint64_t key, uint64_t grain, uint64_t k) {  // in (0, 1), top 53 bits
  uint64_t z = mix(key + grain * STREAM + k * GOLDEN);
  return (static_cast<double>(z >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

class FixBedloadFluid : public Fix {
 public:
  FixBedloadFluid(LAMMPS *lmp, int narg, char **arg)
      : Fix(lmp, narg, arg), c_quad(0.0), c_lin(0.0), flowing(false), y_lo(0.0),
        inv_dy(0.0), y0(0.0), turbulent(false), key(0), start(0), dt(0.0),
        last_step(-1), state(NULL) {
    int iarg = 3;
    while (iarg < narg) {
      if (strcmp(arg[iarg], "drag") == 0 && iarg + 2 < narg) {
        c_quad = number(arg[iarg + 1]);
        c_lin = number(arg[iarg + 2]);
        iarg += 3;
      } else if (strcmp(arg[iarg], "flow") == 0 && iarg + 4 < narg) {
        read_table(arg[iarg + 1]);
        y_lo = number(arg[iarg + 2]);
        inv_dy = 1.0 / number(arg[iarg + 3]);
        y0 = number(arg[iarg + 4]);
        flowing = true;
        iarg += 5;
      } else if (strcmp(arg[iarg], "turbulence") == 0 && iarg + 3 < narg) {
        char *end;
        key = strtoull(arg[iarg + 1], &end, 10);
        if (*end != '\0') error->all(FLERR, "fix bedload/fluid: turbulence KEY is not an integer");
        start = static_cast<bigint>(number(arg[iarg + 2]));
        dt = number(arg[iarg + 3]);
        turbulent = true;
        iarg += 4;
      } else {
        error->all(FLERR, "fix bedload/fluid: expected drag C_QUAD C_LIN [flow FILE Y_LO DY Y0] "
                          "[turbulence KEY START DT]");
      }
    }
    if (turbulent && !flowing) error->all(FLERR, "fix bedload/fluid: turbulence needs a flow");
    peratom_flag = 1;
    size_peratom_cols = NCOLUMNS;
    peratom_freq = 1;
    grow_arrays(atom->nmax);
    atom->add_callback(0);
    for (int i = 0; i < atom->nlocal; i++) {
      for (int m = 0; m < NCOLUMNS; m++) state[i][m] = 0.0;
      state[i][T_NEXT] = -INFINITY;  // the first step draws
    }
  }

  ~FixBedloadFluid() {
    atom->delete_callback(id, 0);
    memory->destroy(state);
  }

  int setmask() { return FixConst::POST_FORCE; }

  void setup(int vflag) { post_force(vflag); }

  void post_force(int) {
    double **x = atom->x, **v = atom->v, **f = atom->f;
    int *mask = atom->mask, *tag = atom->tag;
    const int nlocal = atom->nlocal;
    // a second setup at the same step (a run of 0 steps before) recomputes, not shifts
    const bool shift = update->ntimestep > last_step;
    last_step = update->ntimestep;
    const double t = turbulent ? (update->ntimestep - start) * dt : 0.0;
    const int nrow = static_cast<int>(table.size() / NFLOW);
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      double *s = state[i];
      if (shift) {
        s[SHOWN_X] = s[FORCE_X];
        s[SHOWN_Y] = s[FORCE_Y];
      }
      double ux = 0.0, uy = 0.0;
      if (flowing) {
        int k;
        double w;
        row((x[i][1] - y0 - y_lo) * inv_dy, nrow, k, w);
        const double g = 1.0 - w;
        const double *a = &table[k * NFLOW], *b = &table[(k + 1) * NFLOW];
        ux = g * a[U_E] + w * b[U_E];
        if (turbulent) {
          if (t >= s[T_NEXT]) {
            const uint64_t grain = static_cast<uint64_t>(tag[i] - 1);
            const uint64_t draw = static_cast<uint64_t>(s[DRAWS]);
            const double radius = sqrt(-2.0 * log(uniform(key, grain, 2 * draw)));
            const double angle = 2.0 * M_PI * uniform(key, grain, 2 * draw + 1);
            s[XI] = radius * cos(angle);
            s[ZETA] = radius * sin(angle);
            s[DRAWS] += 1.0;
            s[T_NEXT] = t + g * a[RENEWAL] + w * b[RENEWAL];
          }
          const double gam = g * a[GAMMA] + w * b[GAMMA];
          const double root = g * a[ROOT_1MG2] + w * b[ROOT_1MG2];
          ux += (g * a[SU_PHI] + w * b[SU_PHI]) * s[XI];
          uy = (g * a[SV_PHI] + w * b[SV_PHI]) * (-gam * s[XI] + root * s[ZETA]);
        }
      }
      const double urx = ux - v[i][0];
      const double ury = uy - v[i][1];
      const double c = c_quad * sqrt(urx * urx + ury * ury) + c_lin;
      s[FORCE_X] = c * urx;
      s[FORCE_Y] = c * ury;
      f[i][0] += s[FORCE_X];
      f[i][1] += s[FORCE_Y];
    }
  }

  void grow_arrays(int nmax) {
    memory->grow(state, nmax, NCOLUMNS, "bedload/fluid:state");
    array_atom = state;
  }

  void copy_arrays(int i, int j, int) {
    for (int m = 0; m < NCOLUMNS; m++) state[j][m] = state[i][m];
  }

  int pack_exchange(int i, double *buf) {
    for (int m = 0; m < NCOLUMNS; m++) buf[m] = state[i][m];
    return NCOLUMNS;
  }

  int unpack_exchange(int nlocal, double *buf) {
    for (int m = 0; m < NCOLUMNS; m++) state[nlocal][m] = buf[m];
    return NCOLUMNS;
  }

  double memory_usage() { return atom->nmax * NCOLUMNS * sizeof(double); }

 private:
  double c_quad, c_lin;
  bool flowing;
  std::vector<double> table;  // nrow x NFLOW
  double y_lo, inv_dy, y0;
  bool turbulent;
  uint64_t key;
  bigint start;
  double dt;
  bigint last_step;
  double **state;

  double number(const char *text) {
    char *end;
    double value = strtod(text, &end);
    if (end == text || *end != '\0') error->all(FLERR, "fix bedload/fluid: not a number");
    return value;
  }

  // row index and weight of elevation s (in table steps), clamped as the native kernel
  static void row(double s, int nrow, int &k, double &w) {
    if (s <= 0.0) {
      k = 0;
      w = 0.0;
    } else if (s >= nrow - 1.0) {
      k = nrow - 2;
      w = 1.0;
    } else {
      k = static_cast<int>(s);
      w = s - k;
    }
  }

  void read_table(const char *path) {
    int count = 0;
    if (comm->me == 0) {
      FILE *fh = fopen(path, "r");
      if (fh == NULL) error->one(FLERR, "fix bedload/fluid: cannot open the flow table");
      char line[4096];
      while (fgets(line, sizeof(line), fh)) {
        if (line[0] == '#' || line[strspn(line, " \t\r\n")] == '\0') continue;
        char *p = line, *end;
        strtod(p, &end);  // the elevation: the grid is given by Y_LO and DY
        for (int c = 0; c < NFLOW; c++) {
          p = end;
          double value = strtod(p, &end);
          if (end == p) error->one(FLERR, "fix bedload/fluid: a flow table row is short");
          table.push_back(value);
        }
      }
      fclose(fh);
      count = static_cast<int>(table.size());
    }
    MPI_Bcast(&count, 1, MPI_INT, 0, world);
    table.resize(count);
    MPI_Bcast(table.data(), count, MPI_DOUBLE, 0, world);
    if (count < 2 * NFLOW) error->all(FLERR, "fix bedload/fluid: the flow table needs two rows");
  }
};

class FixBedloadLeapfrog : public Fix {
 public:
  FixBedloadLeapfrog(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg) {
    if (narg != 3) error->all(FLERR, "fix bedload/leapfrog takes no arguments");
  }

  int setmask() { return 0; }

  // called after every force of the setup, in the order the fixes were defined
  void setup(int) {
    double **f = atom->f, **torque = atom->torque;
    int *mask = atom->mask;
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      for (int k = 0; k < 3; k++) {
        f[i][k] *= 2.0;
        torque[i][k] *= 2.0;
      }
    }
  }

  // at the end of a run: undo the half kick of its last forces (nve/sphere's: the spin
  // with the inertia 2/5 m r^2)
  void post_run() {
    double **v = atom->v, **omega = atom->omega, **f = atom->f, **torque = atom->torque;
    double *rmass = atom->rmass, *radius = atom->radius;
    int *mask = atom->mask;
    const double half = 0.5 * update->dt;
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      const double inertia = 0.4 * rmass[i] * radius[i] * radius[i];
      for (int k = 0; k < 3; k++) {
        v[i][k] -= half * f[i][k] / rmass[i];
        omega[i][k] -= half * torque[i][k] / inertia;
      }
    }
  }
};

Fix *create_fluid_fix(LAMMPS *lmp, int narg, char **arg) {
  return new FixBedloadFluid(lmp, narg, arg);
}

Fix *create_leapfrog_fix(LAMMPS *lmp, int narg, char **arg) {
  return new FixBedloadLeapfrog(lmp, narg, arg);
}

// Modify keeps its table of fix styles private. An explicit instantiation may name a
// private member, so this template hands out a pointer to it.
typedef Fix *(*FixCreator)(LAMMPS *, int, char **);
typedef std::map<std::string, FixCreator> *Modify::*FixMap;
FixMap fix_map_member();
template <FixMap member>
struct FixMapOpener {
  friend FixMap fix_map_member() { return member; }
};
template struct FixMapOpener<&Modify::fix_map>;

}  // namespace

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  LAMMPS *lmp = new LAMMPS(argc, argv, MPI_COMM_WORLD);
  std::map<std::string, FixCreator> &styles = *(lmp->modify->*fix_map_member());
  styles["bedload/fluid"] = &create_fluid_fix;
  styles["bedload/leapfrog"] = &create_leapfrog_fix;
  lmp->input->file();
  delete lmp;
  MPI_Barrier(MPI_COMM_WORLD);
  MPI_Finalize();
  return 0;
}
