/*---------------------------------------------------------------------------*\
    triboGasFoam - volume-averaged incompressible gas phase for CFD-DEM
    Part of the cfd-coupler project; built against Debian's OpenFOAM v1912
    (GPL-3.0-or-later), see cfd-coupler/setup-openfoam.sh.

Application
    triboGasFoam

Description
    Transient solver for the incompressible, laminar, volume-averaged gas
    phase of an unresolved CFD-DEM simulation.  The gas occupies the volume
    fraction voidfraction (eps) of each cell and exchanges momentum with the
    particles through

        S = Ksl*(Us - U) + Fexp            [N/m^3]

    with an implicit part (Ksl, the per-cell sum of drag coefficients) and
    an explicit part (Fexp).  Two formulations after Zhou et al. (2010)
    J. Fluid Mech. 661:482-510 are selected in constant/couplingProperties:

      model A:  d(eps U)/dt + div(eps U U) - div(eps tau)
                    = -eps grad(p) + S/rho
      model B:  d(eps U)/dt + div(eps U U) - div(eps tau)
                    = -grad(p) + S/(eps rho)

      continuity:  [d(eps)/dt] + div(eps U) = 0

    p is the kinematic pressure [m^2/s^2], U the interstitial gas velocity.
    The pressure-velocity coupling is PISO (as in icoFoam); with eps = 1 and
    S = 0 the algorithm reduces to icoFoam.

    See docs/triboGasFoam.md.
\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "pisoControl.H"
#include "fixedFluxPressureFvPatchScalarField.H"
#include "triboGasCoupler.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

#include "readFieldIfPresent.H"
#include "particleForceFlux.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

int main(int argc, char *argv[])
{
    argList::addNote
    (
        "Transient PISO solver for the volume-averaged incompressible gas"
        " phase of CFD-DEM (Zhou et al. 2010 model A or B)."
    );

    #include "postProcess.H"

    #include "addCheckCaseOptions.H"
    #include "setRootCaseLists.H"
    #include "createTime.H"
    #include "createMesh.H"

    pisoControl piso(mesh);

    #include "createFields.H"
    #include "initContinuityErrs.H"

    // * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

    Info<< "\nStarting time loop\n" << endl;

    while (runTime.loop())
    {
        Info<< "Time = " << runTime.timeName() << nl << endl;

        // the driving gradient of meanFlux: this step's, felt by the particles too
        meanFlux.newStep();
        coupler.shiftGradp(-meanFlux.accel());

        // Coupler hook: voidfraction, Ksl, Us and Fexp are current here
        #include "updateCouplingFields.H"

        #include "voidfractionCourantNo.H"

        #include "UEqn.H"

        // --- PISO loop
        while (piso.correct())
        {
            #include "pEqn.H"
        }

        runTime.write();
        meanFlux.write();   // the driving gradient reached, for a restart (uniform/)

        runTime.printExecutionTime(Info);
    }

    // the coupler's exchange at the end time, then bye
    coupler.finish(U, p, voidfraction, Ksl, Us, Fexp);

    Info<< "End\n" << endl;

    return 0;
}


// ************************************************************************* //
