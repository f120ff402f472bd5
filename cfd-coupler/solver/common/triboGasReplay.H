// triboGasReplay.H - one-way coupling from a stored gas history (docs/replay.md).
//
// With `replay "DIR";` in constant/couplingProperties the compressible gas solver does not
// solve: at each coupling exchange it sets U, p and rho to the stored gas of a gas-only run
// (the time directories of DIR, written by `run-coupled.py SCENE --gas-only`), linear in time
// between the two stored times around the exchange, and hands them to the coupler hook as it
// would hand its own solution: the particles are located and the gas interpolated at them by
// the same code as in a live run (triboGasCoupler.H).  The gas ignores the particles (the
// coupler's one-way mode).  In parallel every rank reads DIR/processorN (the store decomposed
// as the run).  Nothing is written.
//
// Every stored time needs U, p and rho, except the first, which may lack rho when it is the
// run's start time (a gas-only run writes no rho at its start): there the run's own start
// state is used, and the store's U and p must equal it.  The stored times must cover the run
// and be evenly spaced; a gap, a missing field or a history shorter than the run is a
// FatalError naming the entry replay and its value.
//
// A stored time whose directory is the same directory as the other snapshot's (symbolic links
// resolved: a store held at one time by freeze_store.py links that time under every later one)
// is copied from it (or kept), not read again; a line at the run's end says how many were read.

#ifndef triboGasReplay_H
#define triboGasReplay_H

#include "fvCFD.H"

#include <cstdlib>
#include <string>

namespace Foam
{

class triboGasReplay
{
    fileName dir_;                  // the stored case (or its processorN) as given
    fileName root_;                 // what this rank reads
    instantList times_;             // the stored times, ascending
    scalar interval_ = 0;           // their spacing, s
    bool startOwn_ = false;         // the first stored time is the run's own start state
    //- A stored snapshot: its index into times_ (-1: none), the real directory it came from ("":
    //  the run's own start state) and its fields
    struct Snapshot
    {
        label i = -1;
        std::string dir;
        autoPtr<volVectorField> U;
        autoPtr<volScalarField> p, rho;
    };
    Snapshot a_, b_;                    // the two around the last asked time
    label nRead_ = 0, nCopied_ = 0;     // stored times read from disk, copied or kept

    static std::string num(scalar x) { return std::string(Foam::name(x)); }

    void fail(const std::string& why) const
    {
        FatalErrorInFunction
            << "couplingProperties: replay \"" << dir_.c_str() << "\": " << why.c_str()
            << nl << exit(FatalError);
    }

    template<class FieldType>
    autoPtr<FieldType> read(const fvMesh& mesh, label i, const word& name) const
    {
        IOobject io(name, root_/times_[i].name(), mesh, IOobject::MUST_READ,
                    IOobject::NO_WRITE, false);
        if (!io.typeHeaderOk<FieldType>(true))
        {
            fail("the stored time " + std::string(times_[i].name()) + " has no field "
               + std::string(name) + " (" + std::string(io.objectPath()) + ")");
        }
        return autoPtr<FieldType>(new FieldType(io, mesh));
    }

    //- The directory of stored time i with its symbolic links resolved
    std::string realDir(label i) const
    {
        const fileName d = root_/times_[i].name();
        char* r = ::realpath(d.c_str(), nullptr);
        const std::string s = r ? std::string(r) : std::string(d);
        std::free(r);
        return s;
    }

    //- Stored time i into snapshot sn: kept when sn came from the same directory, a copy of
    //  `other` when that did, else read
    void load
    (
        Snapshot& sn, label i, const Snapshot& other, const volVectorField& U0,
        const volScalarField& p0, const volScalarField& rho0
    )
    {
        if (i == 0 && startOwn_)
        {
            sn.U.reset(new volVectorField("replay:U", U0));
            sn.p.reset(new volScalarField("replay:p", p0));
            sn.rho.reset(new volScalarField("replay:rho", rho0));
            sn.dir.clear();
        }
        else
        {
            const std::string d = realDir(i);
            if (!sn.dir.empty() && d == sn.dir && sn.U.valid())
            {
                ++nCopied_;     // sn holds that directory already (exchanges on the stored times)
            }
            else if (!other.dir.empty() && d == other.dir && other.U.valid())
            {
                sn.U.reset(new volVectorField("replay:U", other.U()));
                sn.p.reset(new volScalarField("replay:p", other.p()));
                sn.rho.reset(new volScalarField("replay:rho", other.rho()));
                ++nCopied_;
            }
            else
            {
                sn.U = read<volVectorField>(U0.mesh(), i, "U");
                sn.p = read<volScalarField>(U0.mesh(), i, "p");
                sn.rho = read<volScalarField>(U0.mesh(), i, "rho");
                ++nRead_;
            }
            sn.dir = d;
        }
        sn.i = i;
    }

public:

    bool active() const { return !dir_.empty(); }
    label nRead() const { return nRead_; }
    label nCopied() const { return nCopied_; }
    scalar interval() const { return interval_; }
    label nTimes() const { return times_.size(); }

    //- Reads the entry replay of dict (absent: inactive); checks the stored times against the
    //  run [startTime, endTime] and the start state (U, p of the run at its start time)
    void setup
    (
        const dictionary& dict, const Time& runTime, const volVectorField& U,
        const volScalarField& p, const volScalarField& rho
    )
    {
        if (!dict.found("replay")) return;
        dir_ = dict.get<fileName>("replay");
        dir_.expand();
        if (dir_.empty()) fail("an empty directory");
        if (!dir_.isAbsolute()) dir_ = runTime.path()/dir_;
        root_ = Pstream::parRun() ? dir_/("processor" + Foam::name(Pstream::myProcNo())) : dir_;
        if (!isDir(root_)) fail("no such directory " + std::string(root_));
        {
            // findTimes lists "constant" first when the directory has one
            DynamicList<instant> ts;
            for (const instant& t : Time::findTimes(root_))
            {
                if (t.name() != "constant") ts.append(t);
            }
            times_ = std::move(ts);
        }
        if (times_.size() < 2)
        {
            fail("fewer than two stored times in " + std::string(root_));
        }
        interval_ = times_[1].value() - times_[0].value();
        for (label i = 1; i < times_.size(); ++i)
        {
            const scalar gap = times_[i].value() - times_[i - 1].value();
            if (mag(gap - interval_) > 1e-6*interval_)
            {
                fail("the stored times are not evenly spaced: " + std::string(times_[i - 1].name())
                   + " to " + std::string(times_[i].name()) + " s is " + num(gap/interval_)
                   + " intervals of " + num(interval_) + " s (a missing time?)");
            }
        }
        const scalar tol = 1e-6*interval_;
        const scalar t0 = runTime.startTime().value(), t1 = runTime.endTime().value();
        if (times_.first().value() > t0 + tol || times_.last().value() < t1 - tol)
        {
            fail("the stored history covers " + std::string(times_.first().name()) + " to "
               + std::string(times_.last().name()) + " s, the run needs " + num(t0)
               + " to " + num(t1) + " s (startTime to endTime)");
        }
        // a first stored time without rho at the run's start: the run's own start state
        IOobject rio("rho", root_/times_[0].name(), U.mesh(), IOobject::MUST_READ,
                     IOobject::NO_WRITE, false);
        if (mag(times_[0].value() - t0) <= tol && !rio.typeHeaderOk<volScalarField>(true))
        {
            startOwn_ = true;
            const autoPtr<volVectorField> Us = read<volVectorField>(U.mesh(), 0, "U");
            const autoPtr<volScalarField> ps = read<volScalarField>(U.mesh(), 0, "p");
            const scalar dU = gMax(mag(Us().primitiveField() - U.primitiveField())());
            const scalar dp = gMax(mag(ps().primitiveField() - p.primitiveField())());
            if (dU > 0 || dp > 0)
            {
                fail("the stored start time " + std::string(times_[0].name()) + " has no rho and "
                   + "its U, p differ from the run's start state (max |dU| " + num(dU)
                   + " m/s, |dp| " + num(dp) + " Pa): not a gas-only run of this case");
            }
        }
        Info<< "Replay: the stored gas of " << root_.c_str() << ", " << times_.size()
            << " times from " << times_.first().name() << " to " << times_.last().name()
            << " s every " << interval_ << " s, linear in time; no gas solve" << nl << endl;
    }

    //- U, p, rho := the stored gas at time t (linear between the stored times around t)
    void set(scalar t, volVectorField& U, volScalarField& p, volScalarField& rho)
    {
        const scalar tol = 1e-6*interval_;
        const scalar s = (t - times_[0].value())/interval_;
        label i = label(std::floor(s + 1e-6));
        if (i < 0 || i >= times_.size() || (i == times_.size() - 1 && s > i + 1e-6))
        {
            fail("time " + num(t) + " s is outside the stored history "
               + std::string(times_.first().name()) + " to " + std::string(times_.last().name()) + " s");
        }
        const bool exact = mag(t - times_[i].value()) <= tol;
        const label j = exact ? i : i + 1;
        // keep the snapshots already read (the exchanges walk forward)
        if (a_.i != i)
        {
            if (b_.i == i)
            {
                a_ = std::move(b_);
                b_ = Snapshot();
            }
            else
            {
                load(a_, i, b_, U, p, rho);
            }
        }
        if (exact)
        {
            U == a_.U();
            p == a_.p();
            rho == a_.rho();
            return;
        }
        if (b_.i != j)
        {
            load(b_, j, a_, U, p, rho);
        }
        const scalar w = (t - times_[i].value())/(times_[j].value() - times_[i].value());
        U == (1 - w)*a_.U() + w*b_.U();
        p == (1 - w)*a_.p() + w*b_.p();
        rho == (1 - w)*a_.rho() + w*b_.rho();
    }
};

} // End namespace Foam

#endif
