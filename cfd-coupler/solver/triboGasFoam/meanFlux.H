// meanFlux.H - a uniform driving pressure gradient that keeps the mean superficial gas velocity
// of the whole domain fixed (a fully periodic box, e.g. the bidisperse scene), read from the
// optional sub-dictionary of constant/couplingProperties
//
//     meanFlux
//     {
//         direction (0 0 1);   // the flow direction (normalised here)
//         flux      0.0;       // target <eps U> . direction over the domain volume, m/s
//         gradient  0.0;       // optional: the driving acceleration at the start, m/s^2
//     }
//
// The gas feels the body acceleration a = G direction (G kinematic, m/s^2: -grad(P_mean)/rho
// plus the gravity the gas equation leaves out), as a pressure gradient: eps a in model A,
// a in model B.  After every pressure corrector G is set (as OpenFOAM's meanVelocityForce
// fvOption does, there for the mean of U) to the value that gives the target flux:
//     G = G0 + (flux - <eps U>.dir) / <eps rAU w>,   w = eps (model A) or 1 (model B),
// and U is corrected by rAU w dG dir.  The coupler sends the particles grad(p) - a, so that in
// model A they feel the buoyancy of the driving gradient (docs/triboGasFoam.md).
//
// Restart: at every write time G is written to <time>/uniform/meanFluxProperties (`gradient`,
// 17 digits); a run that starts from a time with that file continues from it (the dictionary's
// `gradient` is only the value of a run that starts without one), as if it had not stopped.

class meanFluxDriver
{
    const fvMesh& mesh_;
    bool active_;
    vector dir_;
    scalar target_;
    scalar G0_, G_;

public:
    meanFluxDriver(const dictionary& props, const fvMesh& mesh)
    :
        mesh_(mesh),
        active_(props.found("meanFlux")),
        dir_(Zero),
        target_(0),
        G0_(0),
        G_(0)
    {
        if (!active_) return;
        const dictionary& d = props.subDict("meanFlux");
        dir_ = d.get<vector>("direction");
        if (mag(dir_) < SMALL)
        {
            FatalIOErrorInFunction(d)
                << "meanFlux: direction must not be zero, got " << dir_ << nl
                << exit(FatalIOError);
        }
        dir_ /= mag(dir_);
        target_ = d.get<scalar>("flux");
        G0_ = G_ = d.lookupOrDefault<scalar>("gradient", 0.0);
        IOdictionary state(stateIO(IOobject::READ_IF_PRESENT));
        const bool restarted = state.found("gradient");
        if (restarted) G0_ = G_ = state.get<scalar>("gradient");
        Info<< "meanFlux: <eps U> . " << dir_ << " held at " << target_
            << " m/s by a uniform driving gradient (start " << G0_ << " m/s^2"
            << (restarted ? ", read from uniform/meanFluxProperties)" : ")") << nl << endl;
    }

    //- The stored gradient of a time directory: <time>/uniform/meanFluxProperties
    IOobject stateIO(IOobject::readOption r) const
    {
        return IOobject("meanFluxProperties", mesh_.time().timeName(), "uniform", mesh_, r,
                        IOobject::NO_WRITE, false);
    }

    //- At a write time: the gradient reached, for a restart from this time
    void write() const
    {
        if (!active_ || !mesh_.time().writeTime()) return;
        IOdictionary state(stateIO(IOobject::NO_READ));
        state.add("gradient", G_);
        const unsigned prec = IOstream::defaultPrecision(max(IOstream::defaultPrecision(), 17u));
        state.regIOobject::write();
        IOstream::defaultPrecision(prec);
    }

    bool active() const { return active_; }

    //- The driving acceleration of this time step, m/s^2
    vector accel() const { return G0_*dir_; }

    //- A new time step starts from the last corrector's value
    void newStep() { G0_ = G_; }

    //- The mean superficial velocity along the direction, m/s
    scalar flux(const volVectorField& U, const volScalarField& eps) const
    {
        const scalarField& V = U.mesh().V();
        return gSum(eps.primitiveField()*(U.primitiveField() & dir_)*V)/gSum(V);
    }

    //- After a pressure corrector: the gradient that gives the target flux, and U with it
    void correct(volVectorField& U, const volScalarField& eps, const volScalarField& rAU, bool modelA)
    {
        if (!active_) return;
        const scalarField& V = U.mesh().V();
        const scalarField w(modelA ? eps.primitiveField() : scalarField(eps.size(), 1.0));
        const scalar resp = gSum(eps.primitiveField()*rAU.primitiveField()*w*V)/gSum(V);
        const scalar dG = (target_ - flux(U, eps))/resp;
        U.primitiveFieldRef() += rAU.primitiveField()*w*dG*dir_;
        U.correctBoundaryConditions();
        G_ = G0_ + dG;
        Info<< "meanFlux: flux " << flux(U, eps) << " m/s, target " << target_
            << ", driving gradient " << G_ << " m/s^2" << endl;
    }
};
