/*---------------------------------------------------------------------------*\
    triboRhoGasFoam - volume-averaged compressible gas phase for CFD-DEM
    Part of the cfd-coupler project; derived from OpenFOAM v1912's
    rhoPimpleFoam and built against Debian's OpenFOAM v1912
    (GPL-3.0-or-later), see cfd-coupler/setup-openfoam.sh.

Application
    triboRhoGasFoam

Description
    Transient PIMPLE solver for the compressible, laminar, volume-averaged
    gas phase of an unresolved CFD-DEM simulation.  The gas occupies the
    volume fraction voidfraction (eps) of each cell and exchanges momentum
    with the particles through

        S = Ksl*(Us - U) + Fexp            [N/m^3]

    (Ksl implicit, Fexp explicit), model A or B of Zhou et al. (2010):

      continuity:  d(eps rho)/dt + div(eps rho U) = 0
      model A:     d(eps rho U)/dt + div(eps rho U U) - div(eps tau)
                       = -eps grad(p) + S
      model B:     d(eps rho U)/dt + div(eps rho U U) - div(eps tau)
                       = -grad(p) + S/eps
      energy:      d(eps rho (h + K))/dt + div(eps rho U (h + K))
                       - eps dp/dt - div(eps alpha grad(h)) = U & S'
                   (S' = S for model A, S/eps - (1 - eps) grad(p) for B;
                   or the same in internal energy e with div(eps U p)
                   + p d(eps)/dt instead of -eps dp/dt)

    p is the pressure [Pa], rho = rho(p, T) from the thermophysical model
    (e.g. a perfect gas), U the interstitial gas velocity, phi the
    superficial mass flux eps_f rho_f (U_f & S_f) [kg/s].  tau is the
    Newtonian viscous stress with mu from the thermophysical model.  With
    eps = 1 and S = 0 the arithmetic is that of rhoPimpleFoam with a
    laminar (Stokes) model on a static mesh.

    See docs/triboRhoGasFoam.md.
\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "fluidThermo.H"
#include "bound.H"
#include "pimpleControl.H"
#include "pressureControl.H"
#include "fvOptions.H"
#include "fixedFluxPressureFvPatchScalarField.H"
#include "triboGasCoupler.H"
#include "readFieldIfPresent.H"
#include "particleForceFlux.H"
#include "triboGasReplay.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

int main(int argc, char *argv[])
{
    argList::addNote
    (
        "Transient PIMPLE solver for the volume-averaged compressible gas"
        " phase of CFD-DEM (Zhou et al. 2010 model A or B), from rhoPimpleFoam."
    );

    #include "postProcess.H"

    #include "addCheckCaseOptions.H"
    #include "setRootCaseLists.H"
    #include "createTime.H"
    #include "createMesh.H"

    pimpleControl pimple(mesh);

    #include "createTimeControls.H"
    #include "initContinuityErrs.H"
    #include "createFields.H"

    #include "epsCourantNo.H"
    #include "setInitialDeltaT.H"

    // replay "DIR": the stored gas of a gas-only run instead of solving (triboGasReplay.H)
    triboGasReplay replay;
    replay.setup(couplingProperties, runTime, U, p, rho);
    if (replay.active() && !useCoupler)
    {
        FatalIOErrorInFunction(couplingProperties)
            << "replay needs coupler on (the stored gas is for the particles)" << nl
            << exit(FatalIOError);
    }

    // * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

    Info<< "\nStarting time loop\n" << endl;

    while (runTime.run())
    {
        #include "readTimeControls.H"
        #include "epsCourantNo.H"
        #include "setDeltaT.H"

        ++runTime;

        Info<< "Time = " << runTime.timeName() << nl << endl;

        if (replay.active())
        {
            // the fields of the step's start, as a live run hands them to the hook
            if (coupler.due())
            {
                replay.set(runTime.value() - runTime.deltaTValue(), U, p, rho);
            }
            #include "updateCouplingFields.H"
            runTime.printExecutionTime(Info);
            continue;
        }

        // Coupler hook: voidfraction, Ksl, Us and Fexp are current here
        #include "updateCouplingFields.H"
        #include "updateParticleSource.H"

        // superficial density with the new voidfraction (stores the old one)
        epsRho = voidfraction*rho;

        // --- Pressure-velocity PIMPLE corrector loop
        while (pimple.loop())
        {
            if (pimple.firstIter() && !pimple.SIMPLErho())
            {
                #include "epsRhoEqn.H"
            }

            #include "UEqn.H"
            #include "EEqn.H"

            // --- Pressure corrector loop
            while (pimple.correct())
            {
                #include "pEqn.H"
            }
        }

        rho = thermo.rho();
        epsRho = voidfraction*rho;

        runTime.write();

        runTime.printExecutionTime(Info);
    }

    // the coupler's exchange at the end time, then bye
    if (replay.active() && coupler.due())
    {
        replay.set(runTime.value(), U, p, rho);
    }
    if (replay.active())
    {
        Info<< "Replay: " << replay.nRead() << " stored times read, " << replay.nCopied()
            << " copied (linked to the same directory)" << nl << endl;
    }
    coupler.finish(U, p, voidfraction, Ksl, Us, Fexp, couplerRho);

    Info<< "End\n" << endl;

    return 0;
}


// ************************************************************************* //
