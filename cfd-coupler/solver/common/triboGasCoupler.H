// triboGasCoupler.H - the gas-solver side (triboGasFoam, triboRhoGasFoam) of
// the socket coupling with the tribocoupler daemon (cfd-coupler/tribocoupler/);
// the client and the message layout are in cfd-coupler/wire/ (wire.toml,
// tribo_wire.h).
//
// With `coupler on;` in constant/couplingProperties every rank connects to the
// coupler (endpoint from the environment variable TRIBO_COUPLER_ENDPOINT or
// the entry couplerEndpoint, token from TRIBO_COUPLER_TOKEN), sends its own
// cell centres and volumes once, and then at the start of every coupling
// interval its cells' U and grad(p) (kinematic: grad(p)/rho for a solver with
// the pressure in Pa, which passes its density field) and receives voidfraction,
// Ksl, Us and Fexp for its cells.  Every wait has a deadline
// (couplerTimeout, s, default 30); any failure is a FatalError (non-zero exit).
//
// With the coupler's locate "mesh" (docs/coupling-mesh.md) the mesh may be any
// OpenFOAM mesh: this rank locates the particles that the DEM ranks send it in
// its own cells (polyMesh::pointInCell on the last cell of the particle and its
// face neighbours, else polyMesh::findCell; CELL_TETS), spreads their volume and
// sources over the cells of a fixed set of sample points in each sphere (the
// welcome's samples: 1, 14, 64, 256; tribocoupler/grid.py sample_points) and
// interpolates eps, U, grad(p) and rho at the particles (cellPoint).  With the welcome's
// near_wall = f > 0, a centre in no cell of this rank but within f h_max of its nearest wall face
// (h_max the largest V^(1/3) of all ranks' wall cells) is offered the gas of that face's cell
// (mvalues' near: the distance; near_tol: f V^(1/3) of that cell); the DEM rank takes the nearest
// offer of all ranks when no rank claims the particle, if near <= near_tol.

#ifndef triboGasCoupler_H
#define triboGasCoupler_H

#include "triboCouplerClient.H"
#include "interpolationCellPoint.H"
#include "cellPointWeight.H"
#include "indexedOctree.H"
#include "treeDataFace.H"
#include "wallPolyPatch.H"
#include <unordered_map>
#include <cstdio>
#include <ctime>

namespace Foam
{

class triboGasCoupler
{
    tribocoupler::Client client_;
    bool active_;
    label nsteps_;
    label count_;
    label nexchange_;
    scalar timeout_;
    // the direct data path (the coupler's welcome says datapath "direct")
    bool direct_;
    bool overlap_;
    bool oneWay_;
    bool modelA_;
    label ndem_;
    // locate "mesh": this rank locates the particles in its cells
    bool mesh_;
    std::vector<vector> unitSamples_;           // the sample points of the unit sphere
    scalar rho_;                                 // the constant density (kinematic p)
    std::unordered_map<long, label> hint_;       // particle tag -> its cell at the last exchange
    //- The wall tolerance (the welcome's near_wall, a fraction of the wall cell's size; 0: off),
    //  this rank's wall faces, their tree and the largest tolerance of this rank (m)
    scalar nearWall_ = 0;
    labelList wallFaces_;
    autoPtr<indexedOctree<treeDataFace>> wallTree_;
    scalar wallReach_ = 0;
    scalar wallCell_ = 0;           // the largest V^(1/3) of the wall cells of all CFD ranks, m
    double vcell_, epsMin_;
    //- Added to the kinematic grad(p) sent to the particles (triboGasFoam's meanFlux: -a)
    vector gradpShift_;
    //- Messages of later exchanges that came early (DEM ranks do not wait for each other,
    //  and messages of different DEM ranks arrive in any order)
    struct Early { std::string from, header; std::vector<std::string> frames; };
    std::vector<Early> early_;
    //- The overlapped path: eps, U, grad(p) of every cell at the last exchange (what a fetch
    //  gets: the values a request of that exchange got, whichever DEM rank asks)
    std::vector<double> last_;
    //- Checks rows of this rank not yet sent to the coupler (sendChecks), the wall time of the
    //  first waiting row and of the last exchange
    std::vector<std::string> checks_;
    double checksT0_ = 0.0, exchangeT_ = 0.0;
    //- Timing of every exchange, opt-in (environment variable TRIBO_COUPLER_TIMING=FILE: this
    //  rank writes FILE.<rank>, bench/coupling_overhead.py): one row per exchange, in s, of the
    //  gas solver's own wall and thread CPU time since the end of the last exchange, the
    //  exchange's wall and thread CPU time and its wall time blocked in receives (the wait for
    //  the DEM ranks)
    std::FILE* timing_ = nullptr;
    double waitS_ = 0.0, endWall_ = -1.0, endCpu_ = 0.0;

    static double threadCpu()
    {
        timespec ts;
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
        return ts.tv_sec + 1e-9*ts.tv_nsec;
    }

    //- The timing row of one exchange (timing_), written when the exchange returns
    struct TimingRow
    {
        triboGasCoupler& c;
        const label k;
        const double w0, c0;
        explicit TimingRow(triboGasCoupler& cp)
        :
            c(cp), k(cp.nexchange_), w0(cp.timing_ ? tribocoupler::now_s() : 0.0),
            c0(cp.timing_ ? threadCpu() : 0.0)
        {
            c.waitS_ = 0.0;
        }
        ~TimingRow()
        {
            if (!c.timing_) return;
            const double w1 = tribocoupler::now_s(), c1 = threadCpu();
            const bool first = c.endWall_ < 0;
            std::fprintf
            (
                c.timing_, "%ld %.9g %.9g %.9g %.9g %.9g\n", long(k), first ? 0.0 : w0 - c.endWall_,
                first ? 0.0 : c0 - c.endCpu_, w1 - w0, c1 - c0, c.waitS_
            );
            c.endWall_ = w1;
            c.endCpu_ = c1;
        }
    };

    //- The next message of this exchange from a DEM rank (a later one is kept for later)
    void recvDirect(std::string& from, std::string& rh, std::vector<std::string>& in)
    {
        for (size_t i = 0; i < early_.size(); ++i)
        {
            double ex = -1;
            tribocoupler::json_number(early_[i].header, tribowire::key::exchange, ex);
            if (label(ex) == nexchange_)
            {
                from = early_[i].from;
                rh = early_[i].header;
                in = early_[i].frames;
                early_.erase(early_.begin() + i);
                return;
            }
        }
        std::string err;
        while (true)
        {
            const double w0 = timing_ ? tribocoupler::now_s() : 0.0;
            const bool ok = client_.recv_peer(from, rh, in, timeout_, err);
            if (timing_) waitS_ += tribocoupler::now_s() - w0;
            if (!ok)
            {
                fail("exchange " + tribocoupler::json_num(nexchange_) + ": " + err);
            }
            double ex = -1;
            if (!tribocoupler::json_number(rh, tribowire::key::exchange, ex) || label(ex) < nexchange_)
            {
                fail("exchange " + tribocoupler::json_num(nexchange_)
                   + ": unexpected message of a DEM rank: " + rh.substr(0, 200));
            }
            if (label(ex) == nexchange_) return;
            early_.push_back(Early{from, rh, in});
        }
    }

    //- The count of a "senders" message carried in the header of a deposit, prologue or
    //  overlap message (key "senders", wire.toml) into expected; false: a second count
    static bool carriedSenders(const std::string& rh, label& expected)
    {
        double s = -1;
        if (!tribocoupler::json_number(rh, tribowire::key::senders, s)) return true;
        if (expected >= 0) return false;
        expected = label(s + 0.5);
        return true;
    }

    //- The frames of a "fields" message have the sizes of wire.toml for n cells
    static bool framesMatch(const std::vector<std::string>& in, label n)
    {
        namespace fw = tribowire::fields;
        for (int f = 0; f < fw::nframes; ++f)
        {
            if (in[f].size() != size_t(fw::ncomp[f])*n*sizeof(double)) return false;
        }
        return true;
    }

    //- The checks row of an exchange (direct paths), sent with the rows of later exchanges
    //  in one message as the DEM ranks do (fix_cfd_coupling.cpp send_checks; the first row the
    //  header, the later ones one frame each, docs/wire-format.md): a row waits at most
    //  checksWait s of wall time and checksRows exchanges (none after an interval longer than
    //  that), and all go out before the bye. The coupler splits them into the same rows.
    void sendChecks(const std::string& h)
    {
        static const double checksWait = 0.2;
        static const size_t checksRows = 64;
        const double now = tribocoupler::now_s();
        if (checks_.empty()) checksT0_ = now;
        checks_.push_back(h);
        if
        (
            now - checksT0_ >= checksWait || checks_.size() >= checksRows
         || now - exchangeT_ >= checksWait
        )
        {
            flushChecks();
        }
        exchangeT_ = now;
    }

    //- The waiting checks rows to the coupler, in one message
    void flushChecks()
    {
        if (checks_.empty()) return;
        std::vector<tribocoupler::Frame> fr;
        for (size_t i = 1; i < checks_.size(); ++i)
        {
            fr.push_back(tribocoupler::Frame{checks_[i].data(), checks_[i].size()});
        }
        std::string err;
        const bool ok = client_.send(checks_[0], fr, err);
        checks_.clear();
        if (!ok) fail(err);
    }

    void fail(const std::string& msg) const
    {
        FatalErrorInFunction
            << "coupler (rank " << Pstream::myProcNo() << "): " << msg.c_str()
            << nl << exit(FatalError);
    }

    //- The refusal of a DEM rank's message of the wrong type or layout (the direct paths)
    void unexpected(const std::string& rh) const
    {
        fail("exchange " + tribocoupler::json_num(nexchange_)
           + ": unexpected message of a DEM rank: " + rh.substr(0, 200));
    }

    //- A "senders" message (how many DEM ranks send this exchange): its count into
    //  expected, once an exchange
    void readSenders(const std::string& rh, label& expected) const
    {
        double s = -1;
        if (expected >= 0 || !tribocoupler::json_number(rh, tribowire::key::n, s)) unexpected(rh);
        expected = label(s + 0.5);
    }

    //- The kinematic pressure gradient the particles feel: p is kinematic (rho == nullptr)
    //  or in Pa (a solver that passes its density)
    static volVectorField kinematicGradp(const volScalarField& p, const volScalarField* rho)
    {
        return rho ? volVectorField(fvc::grad(p)/(*rho)) : volVectorField(fvc::grad(p));
    }

    //- Add the m rows of a sources frame (cfd-coupler/wire/wire.toml) to the sums of the n
    //  cells: ksum, kv and corr (3 a cell); a cell out of range refuses the message rh
    void addSources
    (
        const std::string& rh,
        const std::string& frame,
        label m,
        label n,
        std::vector<double>& ksum,
        std::vector<double>& kv,
        std::vector<double>& corr
    ) const
    {
        namespace sw = tribowire::sources;
        const double* q = reinterpret_cast<const double*>(frame.data());
        for (label k = 0; k < m; ++k)
        {
            const double* r = q + sw::ncol*k;
            const label i = label(r[sw::cell]);
            if (i < 0 || i >= n) unexpected(rh);
            ksum[i] += r[sw::ksum];
            for (int a = 0; a < 3; ++a)
            {
                kv[3*i + a] += r[sw::kvx + a];
                corr[3*i + a] += r[sw::cx + a];
            }
        }
    }

public:

    triboGasCoupler()
    :
        active_(false), nsteps_(1), count_(0), nexchange_(0), timeout_(30),
        direct_(false), overlap_(false), oneWay_(false), modelA_(true), ndem_(0),
        mesh_(false), rho_(1), vcell_(0), epsMin_(0), gradpShift_(Zero)
    {}

    //- A uniform kinematic pressure gradient the particles feel on top of grad(p), m/s^2
    void shiftGradp(const vector& s) { gradpShift_ = s; }

    bool active() const { return active_; }

    //- The next step() exchanges (the replay loads the stored gas only then)
    bool due() const { return active_ && count_ % nsteps_ == 0; }

    void connect
    (
        const dictionary& dict,
        const fvMesh& mesh,
        const Time& runTime,
        scalar rho,
        scalar nu,
        const word& modelType
    )
    {
        active_ = true;
        timeout_ = dict.lookupOrDefault<scalar>("couplerTimeout", 30);
        std::string endpoint;
        if (const char* e = getenv("TRIBO_COUPLER_ENDPOINT")) endpoint = e;
        if (dict.found("couplerEndpoint"))
        {
            endpoint = dict.get<string>("couplerEndpoint");
        }
        if (endpoint.empty())
        {
            fail("no endpoint: set TRIBO_COUPLER_ENDPOINT or couplerEndpoint");
        }
        std::string token;
        if (const char* t = getenv("TRIBO_COUPLER_TOKEN")) token = t;

        std::string err;
        if (!client_.connect(endpoint, err)) fail(err);
        // where the DEM ranks reach this rank in the direct data path
        if
        (
            !client_.bind_peers
            (
                tribocoupler::Client::peer_endpoint_for(endpoint, Pstream::myProcNo()), err
            )
        )
        {
            fail(err);
        }

        const vectorField& C = mesh.C().primitiveField();
        const scalarField& V = mesh.V().field();
        const label n = mesh.nCells();
        namespace cw = tribowire::cells;
        std::vector<double> cc(cw::ncomp[cw::centre]*n), vol(cw::ncomp[cw::volume]*n);
        for (label i = 0; i < n; ++i)
        {
            for (int c = 0; c < 3; ++c) cc[3*i + c] = C[i][c];
            vol[i] = V[i];
        }
        rho_ = rho;
        const boundBox bb(mesh.points(), false);    // this rank's cells only
        // this rank's wall faces and the largest size V^(1/3) of their cells (the coupler widens
        // this rank's box by near_wall times it)
        {
            DynamicList<label> wf;
            for (const polyPatch& pp : mesh.boundaryMesh())
            {
                if (!isA<wallPolyPatch>(pp)) continue;
                forAll(pp, i) wf.append(pp.start() + i);
            }
            wallFaces_.transfer(wf);
        }
        // the largest V^(1/3) of the wall cells of all CFD ranks: the reach of the wall tolerance
        // and the growth of every rank's bounding box are the same on any cut
        scalar wallCell = 0;
        for (const label f : wallFaces_)
        {
            wallCell = max(wallCell, std::cbrt(V[mesh.faceOwner()[f]]));
        }
        reduce(wallCell, maxOp<scalar>());
        wallCell_ = wallCell;
        namespace k = tribowire::key;
        const double box[6] =
            {bb.min().x(), bb.min().y(), bb.min().z(), bb.max().x(), bb.max().y(), bb.max().z()};
        std::string h = tribocoupler::Header(tribowire::msg::hello)
            .text(k::role, "cfd").num(k::protocol, tribocoupler::kProtocol)
            .text(k::units, tribowire::kUnits).num(k::rank, Pstream::myProcNo())
            .num(k::nranks, Pstream::nProcs()).num(k::dt, runTime.deltaTValue())
            .num(k::rho, rho).num(k::nu, nu).text(k::model, modelType).num(k::ncells, n)
            .text(k::peer, client_.peer_endpoint()).nums(k::bbox, box, 6)
            .num(k::wall_cell, wallCell).text(k::token, token).str();
        std::vector<tribocoupler::Frame> fr;
        fr.push_back(tribocoupler::Frame{cc.data(), cc.size()*sizeof(double)});
        fr.push_back(tribocoupler::Frame{vol.data(), vol.size()*sizeof(double)});
        if (!client_.send(h, fr, err)) fail(err);
        std::string rh;
        std::vector<std::string> in;
        if (!client_.recv(rh, in, timeout_ + 60, err)) fail("handshake: " + err);
        double ns = 0;
        if
        (
            tribocoupler::json_string(rh, tribowire::key::type) != tribowire::msg::welcome
         || !tribocoupler::json_number(rh, tribowire::key::nsteps, ns) || ns < 1
        )
        {
            fail("handshake: unexpected answer " + rh);
        }
        nsteps_ = label(ns + 0.5);
        modelA_ = (modelType == "A");
        direct_ = tribocoupler::json_string(rh, tribowire::key::datapath) == "direct";
        if (direct_)
        {
            double nd = 0;
            oneWay_ = tribocoupler::json_string(rh, tribowire::key::mode) == "one-way";
            if
            (
                !tribocoupler::json_number(rh, tribowire::key::ndem, nd)
             || !tribocoupler::json_number(rh, tribowire::key::vcell, vcell_)
             || !tribocoupler::json_number(rh, tribowire::key::eps_min, epsMin_)
            )
            {
                fail("handshake: incomplete direct-path welcome " + rh);
            }
            ndem_ = label(nd + 0.5);
            mesh_ = tribocoupler::json_string(rh, tribowire::key::locate) == "mesh";
            double ns = 0;
            if (mesh_ && !(tribocoupler::json_number(rh, tribowire::key::samples, ns) && setSamples(label(ns + 0.5))))
            {
                fail("handshake: mesh-locate welcome without a valid samples " + rh);
            }
            double ov = 0;
            overlap_ = tribocoupler::json_number(rh, tribowire::key::overlap, ov) && ov != 0;
            double nw = 0;
            if (tribocoupler::json_number(rh, tribowire::key::near_wall, nw) && nw > 0 && mesh_ && wallFaces_.size())
            {
                nearWall_ = nw;
                wallReach_ = nw*wallCell_;
                Random rnd(17);
                const treeBoundBox tb = treeBoundBox(mesh.points()).extend(rnd, 1e-4);
                wallTree_.reset
                (
                    new indexedOctree<treeDataFace>
                    (
                        treeDataFace(false, mesh, wallFaces_), tb, 8, 10, 3.0
                    )
                );
            }
        }
        if (const char* f = getenv("TRIBO_COUPLER_TIMING"))
        {
            const std::string path = std::string(f) + "." + std::to_string(Pstream::myProcNo());
            timing_ = std::fopen(path.c_str(), "w");
            if (!timing_) fail("TRIBO_COUPLER_TIMING: cannot write " + path);
        }
        Info<< "Coupler: connected to " << endpoint.c_str() << ", interval "
            << nsteps_ << " time steps"
            << (direct_ ? ", direct data path" : "")
            << (overlap_ ? ", overlapped" : "") << nl << endl;
    }

    //- Called at the start of every time step; exchanges every nsteps_ steps.
    //  rho: the gas density field when p is in Pa (grad(p)/rho is sent)
    bool step
    (
        const volVectorField& U,
        const volScalarField& p,
        volScalarField& voidfraction,
        volScalarField& Ksl,
        volVectorField& Us,
        volVectorField& Fexp,
        const volScalarField* rho = nullptr
    )
    {
        bool due = (count_ % nsteps_ == 0);
        ++count_;
        if (due) exchange(U, p, voidfraction, Ksl, Us, Fexp, rho);
        return due;
    }

    //- After the time loop: the exchange at the end time (if due), then bye
    void finish
    (
        const volVectorField& U,
        const volScalarField& p,
        volScalarField& voidfraction,
        volScalarField& Ksl,
        volVectorField& Us,
        volVectorField& Fexp,
        const volScalarField* rho = nullptr
    )
    {
        if (!active_) return;
        if (count_ % nsteps_ == 0) exchange(U, p, voidfraction, Ksl, Us, Fexp, rho);
        flushChecks();
        if (timing_)
        {
            std::fclose(timing_);
            timing_ = nullptr;
        }
        std::string err;
        client_.send
        (
            tribocoupler::Header(tribowire::msg::bye).num(tribowire::key::exchanges, nexchange_).str(),
            std::vector<tribocoupler::Frame>(),
            err
        );
        client_.shutdown();
        active_ = false;
    }

    void exchange
    (
        const volVectorField& U,
        const volScalarField& p,
        volScalarField& voidfraction,
        volScalarField& Ksl,
        volVectorField& Us,
        volVectorField& Fexp,
        const volScalarField* rho = nullptr
    )
    {
        const TimingRow row(*this);
        if (mesh_)
        {
            return exchangeMesh(U, p, voidfraction, Ksl, Us, Fexp, rho);
        }
        if (overlap_)
        {
            return exchangeOverlap(U, p, voidfraction, Ksl, Us, Fexp, rho);
        }
        if (direct_)
        {
            return exchangeDirect(U, p, voidfraction, Ksl, Us, Fexp, rho);
        }
        const label n = U.mesh().nCells();
        const volVectorField gradp(kinematicGradp(p, rho));
        namespace gw = tribowire::gas;
        namespace fw = tribowire::fields;
        std::vector<double> u(gw::ncomp[gw::U]*n), g(gw::ncomp[gw::gradp]*n);
        for (label i = 0; i < n; ++i)
        {
            for (int c = 0; c < 3; ++c)
            {
                u[3*i + c] = U[i][c];
                g[3*i + c] = gradp[i][c] + gradpShift_[c];
            }
        }
        std::string h = tribocoupler::Header(tribowire::msg::gas).num(tribowire::key::exchange, nexchange_)
            .num(tribowire::key::time, U.time().value()).str();
        std::vector<tribocoupler::Frame> fr;
        fr.push_back(tribocoupler::Frame{u.data(), u.size()*sizeof(double)});
        fr.push_back(tribocoupler::Frame{g.data(), g.size()*sizeof(double)});
        std::string err;
        if (!client_.send(h, fr, err)) fail(err);
        std::string rh;
        std::vector<std::string> in;
        const double w0 = timing_ ? tribocoupler::now_s() : 0.0;
        const bool ok = client_.recv(rh, in, timeout_, err);
        if (timing_) waitS_ += tribocoupler::now_s() - w0;
        if (!ok)
        {
            fail("exchange " + tribocoupler::json_num(nexchange_) + ": " + err);
        }
        double ex = -1;
        if
        (
            tribocoupler::json_string(rh, tribowire::key::type) != tribowire::msg::fields
         || !tribocoupler::json_number(rh, tribowire::key::exchange, ex)
         || label(ex) != nexchange_ || int(in.size()) != fw::nframes
         || !framesMatch(in, n)
        )
        {
            fail("unexpected answer of the coupler: " + rh.substr(0, 200));
        }
        const double* e = reinterpret_cast<const double*>(in[fw::voidfraction].data());
        const double* k = reinterpret_cast<const double*>(in[fw::Ksl].data());
        const double* us = reinterpret_cast<const double*>(in[fw::Us].data());
        const double* fx = reinterpret_cast<const double*>(in[fw::Fexp].data());
        scalarField& ef = voidfraction.primitiveFieldRef();
        scalarField& kf = Ksl.primitiveFieldRef();
        vectorField& uf = Us.primitiveFieldRef();
        vectorField& ff = Fexp.primitiveFieldRef();
        for (label i = 0; i < n; ++i)
        {
            ef[i] = e[i];
            kf[i] = k[i];
            uf[i] = vector(us[3*i], us[3*i + 1], us[3*i + 2]);
            ff[i] = vector(fx[3*i], fx[3*i + 1], fx[3*i + 2]);
        }
        finishFields(voidfraction, Ksl, Us, Fexp);
        ++nexchange_;
    }

    //- Boundary values of the new fields; at the first exchange no d(eps)/dt from the
    //  start-up value of voidfraction (the particles were there before the start)
    void finishFields
    (
        volScalarField& voidfraction,
        volScalarField& Ksl,
        volVectorField& Us,
        volVectorField& Fexp
    )
    {
        voidfraction.correctBoundaryConditions();
        if (nexchange_ == 0)
        {
            voidfraction.oldTime().primitiveFieldRef() = voidfraction.primitiveField();
            voidfraction.oldTime().correctBoundaryConditions();
        }
        Ksl.correctBoundaryConditions();
        Us.correctBoundaryConditions();
        Fexp.correctBoundaryConditions();
    }

    //- The void fraction of the summed solid volumes (tribocoupler/physics.py)
    void voidFraction
    (
        const std::vector<double>& solid, std::vector<double>& eps, double& vSolid, double& vDropped
    ) const
    {
        const double cap = (1.0 - epsMin_)*vcell_;
        eps.resize(solid.size());
        vSolid = vDropped = 0;
        for (size_t i = 0; i < solid.size(); ++i)
        {
            vDropped += std::max(solid[i] - cap, 0.0);
            eps[i] = 1.0 - std::min(solid[i], cap)/vcell_;
            vSolid += (1.0 - eps[i])*vcell_;
        }
    }

    //- The fields of the gas from the summed particle sources, then the checks of this rank
    //  to the coupler (every direct path): per cell eps, ksum = sum K, kv = sum K v (3 per
    //  cell), corr = sum K (U - u_p) (3 per cell); vol: the cells' volumes (null: the uniform
    //  grid's vcell)
    void setFields
    (
        const volVectorField& U,
        const double* eps,
        const double* ksum,
        const double* kv,
        const double* corr,
        const scalarField* vol,
        double vSolid,
        double vDropped,
        double t0,
        volScalarField& voidfraction,
        volScalarField& Ksl,
        volVectorField& Us,
        volVectorField& Fexp
    )
    {
        const label n = U.mesh().nCells();
        // 4. the fields of the gas (model-A convention; model B divides by eps in the solver):
        //    Ksl (Us - U) + Fexp = sum K (v - u_p) / V, the momentum the particles take
        scalarField& ef = voidfraction.primitiveFieldRef();
        scalarField& kf = Ksl.primitiveFieldRef();
        vectorField& uf = Us.primitiveFieldRef();
        vectorField& ff = Fexp.primitiveFieldRef();
        double pGas[3] = {0, 0, 0};
        for (label i = 0; i < n; ++i)
        {
            const double vc = vol ? (*vol)[i] : vcell_;
            double k = ksum[i]/vc;
            vector us(Zero), fx(Zero);
            for (int a = 0; a < 3; ++a)
            {
                us[a] = ksum[i] > 0 ? kv[3*i + a]/ksum[i] : 0.0;
                fx[a] = corr[3*i + a]/vc;
            }
            if (!modelA_)
            {
                k *= eps[i];
                fx *= eps[i];
            }
            for (int a = 0; a < 3; ++a)
            {
                double src = k*(us[a] - U[i][a]) + fx[a];
                if (!modelA_) src /= eps[i];
                pGas[a] += src*vc;
            }
            if (oneWay_)
            {
                ef[i] = 1.0;
                kf[i] = 0.0;
                uf[i] = Zero;
                ff[i] = Zero;
            }
            else
            {
                ef[i] = eps[i];
                kf[i] = k;
                uf[i] = us;
                ff[i] = fx;
            }
        }
        finishFields(voidfraction, Ksl, Us, Fexp);
        // 5. the checks of this rank to the coupler
        namespace k = tribowire::key;
        const double pg[3] = {pGas[0], pGas[1], pGas[2]};
        std::string h = tribocoupler::Header(tribowire::msg::checks).num(k::exchange, nexchange_)
            .text(k::role, "cfd").num(k::rank, Pstream::myProcNo()).num(k::v_solid_cells, vSolid)
            .num(k::v_dropped, vDropped).nums(k::p_gas, pg, 3)
            .num(k::t_compute, tribocoupler::now_s() - t0).str();
        sendChecks(h);
    }

    //- The cells' values (eps, U, kinematic grad(p)) of a request, in its order
    std::vector<double> cellValues
    (
        const std::vector<label>& cells,
        const std::vector<double>& eps,
        const volVectorField& U,
        const volVectorField& gradp
    )
    {
        namespace cw = tribowire::cellvalues;
        std::vector<double> v(cells.size()*cw::ncol);
        for (size_t k = 0; k < cells.size(); ++k)
        {
            const label i = cells[k];
            double* o = &v[cw::ncol*k];
            o[cw::eps] = eps[i];
            for (int a = 0; a < 3; ++a)
            {
                o[cw::Ux + a] = U[i][a];
                o[cw::gx + a] = gradp[i][a] + gradpShift_[a];
            }
        }
        return v;
    }

    void replyValues(const std::string& who, label ex, const std::vector<double>& v)
    {
        namespace cw = tribowire::cellvalues;
        std::string err;
        std::vector<tribocoupler::Frame> fr(1, tribocoupler::Frame{v.data(), v.size()*sizeof(double)});
        std::string h = tribocoupler::Header(tribowire::msg::cellvalues).num(tribowire::key::exchange, ex)
            .num(tribowire::key::m, v.size()/cw::ncol).str();
        if (!client_.reply_peer(who, h, fr, err)) fail(err);
    }

    //- The overlapped direct path (coupling.overlap): the deposits, sources and requests of
    //  the DEM ranks' exchange n in one message each; this rank sets its fields and answers
    //  the requests with eps, U and grad(p) of exchange n, which the DEM ranks use at n + 1
    //  (at exchange 0 a prologue first gets the values of exchange 0; a fetch is answered at
    //  once with the fields at the start of this exchange)
    void exchangeOverlap
    (
        const volVectorField& U,
        const volScalarField& p,
        volScalarField& voidfraction,
        volScalarField& Ksl,
        volVectorField& Us,
        volVectorField& Fexp,
        const volScalarField* rho
    )
    {
        namespace dw = tribowire::deposit;
        namespace sw = tribowire::sources;
        const double t0 = tribocoupler::now_s();
        const label n = U.mesh().nCells();
        const volVectorField gradp(kinematicGradp(p, rho));
        std::vector<double> eps0;
        std::vector<double> solid(n, 0.0), solid0(n, 0.0);
        std::vector<double> ksum(n, 0.0), kv(3*n, 0.0), corr(3*n, 0.0);
        std::vector<std::string> who, who0;
        std::vector<std::vector<label>> asked, asked0;
        label expected = -1;
        const bool prologue = nexchange_ == 0;
        auto wrong = [&](const std::string& rh) { unexpected(rh); };
        auto rows = [&](const std::string& rh, const std::string& f, const char* key, int ncol)
        {
            double m = -1;
            if (!tribocoupler::json_number(rh, key, m) || m < 0 || f.size() != size_t(m)*ncol*sizeof(double))
            {
                wrong(rh);
            }
            return label(m);
        };
        auto cellsOf = [&](const std::string& rh, const std::string& f, label m, int ncol, int col)
        {
            const double* d = reinterpret_cast<const double*>(f.data());
            std::vector<label> c(m);
            for (label k = 0; k < m; ++k)
            {
                c[k] = label(d[ncol*k + col]);
                if (c[k] < 0 || c[k] >= n) wrong(rh);
            }
            return c;
        };
        namespace rw = tribowire::request;
        while (expected < 0 || label(who.size()) < expected)
        {
            std::string from, rh;
            std::vector<std::string> in;
            recvDirect(from, rh, in);
            const std::string type = tribocoupler::json_string(rh, tribowire::key::type);
            if (type == tribowire::msg::senders)
            {
                readSenders(rh, expected);
            }
            else if (type == tribowire::msg::fetch)
            {
                namespace cw = tribowire::cellvalues;
                if (in.size() != 1 || last_.size() != size_t(n)*cw::ncol) wrong(rh);
                const label r = rows(rh, in[0], "r", rw::ncol);
                const std::vector<label> c = cellsOf(rh, in[0], r, rw::ncol, rw::cell);
                std::vector<double> v(c.size()*cw::ncol);
                for (size_t k = 0; k < c.size(); ++k)
                {
                    std::copy_n(&last_[cw::ncol*c[k]], cw::ncol, &v[cw::ncol*k]);
                }
                replyValues(from, nexchange_ - 1, v);
            }
            else if (type == tribowire::msg::prologue && prologue)
            {
                if (in.size() != 2 || !carriedSenders(rh, expected)) wrong(rh);
                const label m = rows(rh, in[0], "m", dw::ncol);
                const std::vector<label> c = cellsOf(rh, in[0], m, dw::ncol, dw::cell);
                const double* d = reinterpret_cast<const double*>(in[0].data());
                for (label k = 0; k < m; ++k) solid0[c[k]] += d[dw::ncol*k + dw::solid];
                who0.push_back(from);
                asked0.push_back(cellsOf(rh, in[1], rows(rh, in[1], "r", rw::ncol), rw::ncol, rw::cell));
                if (expected >= 0 && label(who0.size()) == expected)
                {
                    // every prologue is in: the values of exchange 0 to each
                    double vs, vd;
                    voidFraction(solid0, eps0, vs, vd);
                    for (size_t s = 0; s < who0.size(); ++s)
                    {
                        replyValues(who0[s], nexchange_, cellValues(asked0[s], eps0, U, gradp));
                    }
                }
            }
            else if (type == tribowire::msg::overlap)
            {
                if (in.size() != 3 || !carriedSenders(rh, expected)) wrong(rh);
                if (prologue && label(who0.size()) != expected) wrong(rh);
                const label m = rows(rh, in[0], "m", dw::ncol);
                const std::vector<label> c = cellsOf(rh, in[0], m, dw::ncol, dw::cell);
                const double* d = reinterpret_cast<const double*>(in[0].data());
                for (label k = 0; k < m; ++k) solid[c[k]] += d[dw::ncol*k + dw::solid];
                if (rows(rh, in[1], "m", sw::ncol) != m) wrong(rh);
                addSources(rh, in[1], m, n, ksum, kv, corr);
                who.push_back(from);
                asked.push_back(cellsOf(rh, in[2], rows(rh, in[2], "r", rw::ncol), rw::ncol, rw::cell));
            }
            else
            {
                wrong(rh);
            }
        }
        std::vector<double> eps;
        double vSolid, vDropped;
        voidFraction(solid, eps, vSolid, vDropped);
        setFields(U, eps.data(), ksum.data(), kv.data(), corr.data(), nullptr, vSolid, vDropped, t0, voidfraction, Ksl, Us, Fexp);
        for (size_t s = 0; s < who.size(); ++s)
        {
            replyValues(who[s], nexchange_, cellValues(asked[s], eps, U, gradp));
        }
        std::vector<label> all(n);
        for (label i = 0; i < n; ++i) all[i] = i;
        last_ = cellValues(all, eps, U, gradp);
        ++nexchange_;
    }

    //- The direct data path: the deposits of the DEM ranks that touch this rank's cells,
    //  eps, U and grad(p) back to each, then their sources (cfd-coupler/wire/wire.toml)
    void exchangeDirect
    (
        const volVectorField& U,
        const volScalarField& p,
        volScalarField& voidfraction,
        volScalarField& Ksl,
        volVectorField& Us,
        volVectorField& Fexp,
        const volScalarField* rho
    )
    {
        namespace dw = tribowire::deposit;
        namespace sw = tribowire::sources;
        const double t0 = tribocoupler::now_s();
        const label n = U.mesh().nCells();
        const volVectorField gradp(kinematicGradp(p, rho));
        std::vector<double> solid(n, 0.0);
        std::vector<std::string> who;                // routing ids of the depositors
        std::vector<std::vector<label>> cells;       // their cells, in their order
        label expected = -1;
        std::string err;
        auto wrong = [&](const std::string& rh) { unexpected(rh); };
        // 1. the deposits (and from one DEM rank how many there are)
        while (expected < 0 || label(who.size()) < expected)
        {
            std::string from, rh;
            std::vector<std::string> in;
            recvDirect(from, rh, in);
            double m = -1;
            const std::string type = tribocoupler::json_string(rh, tribowire::key::type);
            if (type == tribowire::msg::senders)
            {
                readSenders(rh, expected);
                continue;
            }
            if
            (
                type != tribowire::msg::deposit || !tribocoupler::json_number(rh, tribowire::key::m, m)
             || in.size() != 1 || in[0].size() != size_t(m)*dw::ncol*sizeof(double)
             || !carriedSenders(rh, expected)
            )
            {
                wrong(rh);
            }
            const double* d = reinterpret_cast<const double*>(in[0].data());
            std::vector<label> c(static_cast<size_t>(m));
            for (label k = 0; k < label(m); ++k)
            {
                c[k] = label(d[dw::ncol*k + dw::cell]);
                if (c[k] < 0 || c[k] >= n) wrong(rh);
                solid[c[k]] += d[dw::ncol*k + dw::solid];
            }
            who.push_back(from);
            cells.push_back(c);
        }
        // 2. void fraction and the cells' values to each depositor
        std::vector<double> eps;
        double vSolid = 0, vDropped = 0;
        voidFraction(solid, eps, vSolid, vDropped);
        for (size_t s = 0; s < who.size(); ++s)
        {
            replyValues(who[s], nexchange_, cellValues(cells[s], eps, U, gradp));
        }
        // 3. the sources
        std::vector<double> ksum(n, 0.0), kv(3*n, 0.0), corr(3*n, 0.0);
        for (label got = 0; got < label(who.size()); ++got)
        {
            std::string from, rh;
            std::vector<std::string> in;
            recvDirect(from, rh, in);
            double m = -1;
            if
            (
                tribocoupler::json_string(rh, tribowire::key::type) != tribowire::msg::sources
             || !tribocoupler::json_number(rh, tribowire::key::m, m) || in.size() != 1
             || in[0].size() != size_t(m)*sw::ncol*sizeof(double)
            )
            {
                wrong(rh);
            }
            addSources(rh, in[0], label(m), n, ksum, kv, corr);
        }
        setFields(U, eps.data(), ksum.data(), kv.data(), corr.data(), nullptr, vSolid, vDropped, t0, voidfraction, Ksl, Us, Fexp);
        ++nexchange_;
    }

    //- The cell of this rank that holds the centre pt of particle tag (-1: none), searched
    //  from the particle's cell of the last exchange
    label locate(const fvMesh& mesh, const point& pt, long tag)
    {
        auto it = hint_.find(tag);
        const label seed = it != hint_.end() && it->second < mesh.nCells() ? it->second : -1;
        const label c = locateFrom(mesh, pt, seed);
        if (c >= 0) hint_[tag] = c;
        else if (it != hint_.end()) hint_.erase(it);
        return c;
    }

    //- The cell of this rank's wall face nearest pt within the reach (nearWall_ times the largest
    //  wall cell of all ranks), the distance d (m) and that cell's tolerance tol = nearWall_
    //  V^(1/3) (m); -1: none (or off).  The tolerance is applied by the DEM rank to the nearest
    //  offer of all ranks, so a nearer face of another rank that fails its own tolerance is not
    //  overruled by this rank's farther one: the choice does not depend on the cut.
    label nearWallCell(const fvMesh& mesh, const point& pt, scalar& d, scalar& tol) const
    {
        d = -1;
        tol = 0;
        if (!wallTree_.valid()) return -1;
        const pointIndexHit hit = wallTree_().findNearest(pt, sqr(wallReach_));
        if (!hit.hit()) return -1;
        const label c = mesh.faceOwner()[wallFaces_[hit.index()]];
        d = mag(hit.hitPoint() - pt);
        tol = nearWall_*std::cbrt(mesh.V()[c]);
        return c;
    }

    //- The sample points of the unit sphere (tribocoupler/grid.py sample_points); false: no such set
    bool setSamples(label n)
    {
        unitSamples_.clear();
        if (n == 1)
        {
            unitSamples_.push_back(vector(Zero));
            return true;
        }
        if (n == 14)
        {
            const scalar rho = std::cbrt(0.5);
            for (int a = 0; a < 3; ++a)
            {
                for (int sgn = -1; sgn <= 1; sgn += 2)
                {
                    vector d(Zero);
                    d[a] = sgn;
                    unitSamples_.push_back(rho*d);
                }
            }
            for (int a = -1; a <= 1; a += 2)
                for (int b = -1; b <= 1; b += 2)
                    for (int c = -1; c <= 1; c += 2)
                        unitSamples_.push_back(rho*vector(a, b, c)/std::sqrt(3.0));
            return true;
        }
        label shells = 0, m = 0;
        if (n == 64) { shells = 2; m = 32; }
        else if (n == 256) { shells = 4; m = 64; }
        else return false;
        const scalar pi = constant::mathematical::pi;
        for (label k = 0; k < shells; ++k)
        {
            const scalar rho = std::cbrt((k + 0.5)/shells);
            for (label j = 0; j < m; ++j)
            {
                const scalar t = j + 0.5;
                const scalar z = 1.0 - 2.0*t/m;
                const scalar phi = pi*(1.0 + std::sqrt(5.0))*t;
                const scalar sz = std::sqrt(1.0 - z*z);
                unitSamples_.push_back(rho*vector(sz*std::cos(phi), sz*std::sin(phi), z));
            }
        }
        return true;
    }

    //- The cell of this rank that holds pt (-1: none), searched from the cell seed (-1: none)
    //  and its face neighbours first, else in the cell tree
    static label locateFrom(const fvMesh& mesh, const point& pt, label seed)
    {
        if (seed >= 0)
        {
            if (mesh.pointInCell(pt, seed, polyMesh::CELL_TETS)) return seed;
            for (const label f : mesh.cells()[seed])
            {
                if (!mesh.isInternalFace(f)) continue;
                label o = mesh.faceOwner()[f];
                if (o == seed) o = mesh.faceNeighbour()[f];
                if (mesh.pointInCell(pt, o, polyMesh::CELL_TETS)) return o;
            }
        }
        return mesh.findCell(pt, polyMesh::CELL_TETS);
    }

    //- The direct data path on any mesh (locate "mesh", docs/coupling-mesh.md): the
    //  particles of the DEM ranks whose sphere touches this rank's bounding box; the rank
    //  whose cell holds the centre claims it; each rank puts the volume of the particle's
    //  sample points in its cells; eps, U, grad(p) [Pa/m] and rho at each claimed particle
    //  back; then the particle's K and u, and the sources at the sample points
    void exchangeMesh
    (
        const volVectorField& U,
        const volScalarField& p,
        volScalarField& voidfraction,
        volScalarField& Ksl,
        volVectorField& Us,
        volVectorField& Fexp,
        const volScalarField* rho
    )
    {
        namespace mp = tribowire::mparticles;
        namespace mv = tribowire::mvalues;
        namespace ms = tribowire::msources;
        const double t0 = tribocoupler::now_s();
        const fvMesh& mesh = U.mesh();
        const label n = mesh.nCells();
        const scalarField& V = mesh.V().field();
        const double pi = constant::mathematical::pi;
        const label ns = unitSamples_.size();
        std::vector<std::string> who;                  // routing ids of the senders
        std::vector<std::vector<double>> rows;         // their particles
        std::vector<std::vector<label>> cells;         // the cell of each centre (-1: not here)
        std::vector<std::vector<label>> scells;        // the cells of its samples (-1: not here)
        std::vector<std::vector<label>> ncells;        // near_wall: the wall cell offered (-1: none)
        std::vector<std::vector<double>> ndist;        // and the centre's distance to its face
        std::vector<std::vector<double>> ntol;         // and that cell's wall tolerance (m)
        label expected = -1;
        std::string err;
        auto wrong = [&](const std::string& rh) { unexpected(rh); };
        // 1. the particles, located; the volume of their samples into the cells
        scalarField solid(n, 0.0);
        while (expected < 0 || label(who.size()) < expected)
        {
            std::string from, rh;
            std::vector<std::string> in;
            recvDirect(from, rh, in);
            double m = -1;
            const std::string type = tribocoupler::json_string(rh, tribowire::key::type);
            if (type == tribowire::msg::senders)
            {
                readSenders(rh, expected);
                continue;
            }
            if
            (
                type != tribowire::msg::mparticles || !tribocoupler::json_number(rh, tribowire::key::m, m)
             || in.size() != 1 || in[0].size() != size_t(m)*mp::ncol*sizeof(double)
            )
            {
                wrong(rh);
            }
            const double* d = reinterpret_cast<const double*>(in[0].data());
            std::vector<double> r(d, d + size_t(m)*mp::ncol);
            std::vector<label> c(static_cast<size_t>(m)), sc(size_t(m)*ns), nc(size_t(m), -1);
            std::vector<double> nd(size_t(m), -1.0), nt(size_t(m), 0.0);
            for (label k = 0; k < label(m); ++k)
            {
                const double* q = &r[mp::ncol*k];
                const point x(q[mp::x], q[mp::y], q[mp::z]);
                const scalar rad = 0.5*q[mp::d];
                const scalar vs = pi/6.0*q[mp::d]*q[mp::d]*q[mp::d]/ns;
                c[k] = locate(mesh, x, long(q[mp::tag]));
                if (c[k] < 0 && nearWall_ > 0) nc[k] = nearWallCell(mesh, x, nd[k], nt[k]);
                for (label j = 0; j < ns; ++j)
                {
                    const label i =
                        ns == 1 ? c[k] : locateFrom(mesh, x + rad*unitSamples_[j], c[k]);
                    sc[ns*k + j] = i;
                    if (i >= 0) solid[i] += vs;
                }
            }
            who.push_back(from);
            rows.push_back(r);
            cells.push_back(c);
            scells.push_back(sc);
            ncells.push_back(nc);
            ndist.push_back(nd);
            ntol.push_back(nt);
        }
        // 2. the void fraction (at least eps_min) and the gas at the claimed particles
        volScalarField epsP(IOobject("tribo:epsP", mesh.time().timeName(), mesh), voidfraction);
        scalarField& ep = epsP.primitiveFieldRef();
        double vSolid = 0, vDropped = 0;
        auto voidFraction = [&]()
        {
            vSolid = vDropped = 0;
            for (label i = 0; i < n; ++i)
            {
                const double cap = (1.0 - epsMin_)*V[i];
                vDropped += std::max(solid[i] - cap, 0.0);
                ep[i] = 1.0 - std::min(solid[i], cap)/V[i];
                vSolid += std::min(solid[i], cap);
            }
        };
        voidFraction();
        epsP.correctBoundaryConditions();
        // the pressure gradient in Pa/m: p in Pa (rho given) or kinematic (times rho_)
        const volVectorField gradP(rho ? volVectorField(fvc::grad(p)) : volVectorField(fvc::grad(p)*rho_));
        const interpolationCellPoint<scalar> epsI(epsP);
        const interpolationCellPoint<vector> UI(U), gI(gradP);
        autoPtr<interpolationCellPoint<scalar>> rhoI;
        if (rho) rhoI.reset(new interpolationCellPoint<scalar>(*rho));
        for (size_t s = 0; s < who.size(); ++s)
        {
            const size_t m = cells[s].size();
            std::vector<double> v(m*mv::ncol, 0.0);
            for (size_t k = 0; k < m; ++k)
            {
                double* o = &v[mv::ncol*k];
                for (label j = 0; j < ns; ++j) o[mv::samples] += scells[s][ns*k + j] >= 0 ? 1 : 0;
                o[mv::near] = -1;
                const label i = cells[s][k];
                const label w = ncells[s][k];
                if (i < 0 && w >= 0)
                {
                    // in no cell of this rank, within the wall tolerance: the gas of the wall cell
                    o[mv::near] = ndist[s][k];
                    o[mv::near_tol] = ntol[s][k];
                    o[mv::eps] = std::min(std::max(double(ep[w]), epsMin_), 1.0);
                    o[mv::rho] = rho ? (*rho)[w] : rho_;
                    for (int a = 0; a < 3; ++a)
                    {
                        o[mv::Ux + a] = U[w][a];
                        o[mv::gx + a] = gradP[w][a];
                    }
                }
                if (i < 0) continue;
                const double* q = &rows[s][mp::ncol*k];
                // the tet of the cell that holds the particle and its weights, once for all fields
                const cellPointWeight cpw(mesh, point(q[mp::x], q[mp::y], q[mp::z]), i);
                const vector u = UI.interpolate(cpw);
                const vector g = gI.interpolate(cpw);
                o[mv::claimed] = 1;
                // eps at the particle: never above 1 nor below eps_min
                o[mv::eps] = std::min(std::max(double(epsI.interpolate(cpw)), epsMin_), 1.0);
                o[mv::rho] = rho ? rhoI().interpolate(cpw) : rho_;
                for (int a = 0; a < 3; ++a)
                {
                    o[mv::Ux + a] = u[a];
                    o[mv::gx + a] = g[a];
                }
            }
            std::vector<tribocoupler::Frame> fr(1, tribocoupler::Frame{v.data(), v.size()*sizeof(double)});
            std::string h = tribocoupler::Header(tribowire::msg::mvalues)
                .num(tribowire::key::exchange, nexchange_).num(tribowire::key::m, m).str();
            if (!client_.reply_peer(who[s], h, fr, err)) fail(err);
        }
        // 3. K and u of the particles: the sources at their sample points in this rank's cells
        std::vector<double> ks(n, 0.0), kv(3*n, 0.0), ku(3*n, 0.0);
        bool nearVolume = false;
        for (label got = 0; got < label(who.size()); ++got)
        {
            std::string from, rh;
            std::vector<std::string> in;
            recvDirect(from, rh, in);
            size_t s = 0;
            while (s < who.size() && who[s] != from) ++s;
            double m = -1;
            if
            (
                s == who.size()
             || tribocoupler::json_string(rh, tribowire::key::type) != tribowire::msg::msources
             || !tribocoupler::json_number(rh, tribowire::key::m, m) || size_t(m) != cells[s].size()
             || in.size() != 1 || in[0].size() != size_t(m)*ms::ncol*sizeof(double)
            )
            {
                wrong(rh);
            }
            const double* d = reinterpret_cast<const double*>(in[0].data());
            for (size_t k = 0; k < size_t(m); ++k)
            {
                const double* r = d + ms::ncol*k;
                const double K = r[ms::K]/ns;
                const double* q = &rows[s][mp::ncol*k];
                const label w = ncells[s][k];
                if (r[ms::miss] > 0 && w >= 0)
                {
                    // this rank's wall cell took the particle: the volume and the sources of its
                    // sample points in no rank's cell go there
                    solid[w] += r[ms::miss]*pi/6.0*q[mp::d]*q[mp::d]*q[mp::d];
                    nearVolume = true;
                    const double Km = r[ms::K]*r[ms::miss];
                    ks[w] += Km;
                    for (int a = 0; a < 3; ++a)
                    {
                        kv[3*w + a] += Km*q[mp::vx + a];
                        ku[3*w + a] += Km*r[ms::ux + a];
                    }
                }
                if (K == 0.0) continue;
                for (label j = 0; j < ns; ++j)
                {
                    const label i = scells[s][ns*k + j];
                    if (i < 0) continue;
                    ks[i] += K;
                    for (int a = 0; a < 3; ++a)
                    {
                        kv[3*i + a] += K*q[mp::vx + a];
                        ku[3*i + a] += K*r[ms::ux + a];
                    }
                }
            }
        }
        // 4. the fields of the gas and the checks: sum K (U - u_p) per cell from sum K and sum K u_p
        if (nearVolume) voidFraction();
        std::vector<double> corr(3*n);
        for (label i = 0; i < n; ++i)
        {
            for (int a = 0; a < 3; ++a) corr[3*i + a] = ks[i]*U[i][a] - ku[3*i + a];
        }
        setFields
        (
            U, ep.cdata(), ks.data(), kv.data(), corr.data(), &V, vSolid, vDropped, t0,
            voidfraction, Ksl, Us, Fexp
        );
        ++nexchange_;
    }
};

} // End namespace Foam

#endif
