// * * * * * * * * * * * * * Physical properties  * * * * * * * * * * * * * //

Info<< "Reading transportProperties\n" << endl;

IOdictionary transportProperties
(
    IOobject
    (
        "transportProperties",
        runTime.constant(),
        mesh,
        IOobject::MUST_READ_IF_MODIFIED,
        IOobject::NO_WRITE
    )
);

// Kinematic viscosity of the gas [m^2/s]
dimensionedScalar nu("nu", dimViscosity, transportProperties);

// Gas density [kg/m^3]; converts the particle source [N/m^3] to the
// kinematic form of the momentum equation
dimensionedScalar rho("rho", dimDensity, transportProperties);


// * * * * * * * * * * * * * Coupling properties  * * * * * * * * * * * * * //

Info<< "Reading couplingProperties\n" << endl;

IOdictionary couplingProperties
(
    IOobject
    (
        "couplingProperties",
        runTime.constant(),
        mesh,
        IOobject::MUST_READ,
        IOobject::NO_WRITE
    )
);

#include "readCouplingProperties.H"


// * * * * * * * * * * * * * * * Gas fields * * * * * * * * * * * * * * * * //

Info<< "Reading field p\n" << endl;
volScalarField p
(
    IOobject
    (
        "p",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);

Info<< "Reading field U\n" << endl;
volVectorField U
(
    IOobject
    (
        "U",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);


// * * * * * * * * * * * * * Coupling fields  * * * * * * * * * * * * * * * //
// Read from the time directory at start-up; later overwritten by a coupler.

Info<< "Reading field voidfraction\n" << endl;
volScalarField voidfraction
(
    IOobject
    (
        "voidfraction",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);

Info<< "Reading field Ksl (implicit drag coefficient) if present\n" << endl;
volScalarField Ksl
(
    IOobject
    (
        "Ksl",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedScalar(dimDensity/dimTime, Zero),
    "zeroGradient"
);

Info<< "Reading field Us (particle mean velocity) if present\n" << endl;
volVectorField Us
(
    IOobject
    (
        "Us",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedVector(dimVelocity, Zero),
    "zeroGradient"
);

Info<< "Reading field Fexp (explicit particle force density) if present\n"
    << endl;
volVectorField Fexp
(
    IOobject
    (
        "Fexp",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedVector(dimForce/dimVolume, Zero),
    "zeroGradient"
);

// Keep the old-time void fraction from the start, so that d(eps)/dt sees a
// change made by the coupler (or readCouplingFields) in the first step
voidfraction.oldTime();

// Face values of the void fraction, refreshed in updateCouplingFields.H
surfaceScalarField voidfractionf
(
    "voidfractionf",
    fvc::interpolate(voidfraction)
);


// * * * * * * * * * * * * * * * * Flux * * * * * * * * * * * * * * * * * * //

// phi is the superficial volume flux eps_f*(U_f & S_f) [m^3/s]
Info<< "Reading/calculating face flux field phi\n" << endl;
surfaceScalarField phi
(
    IOobject
    (
        "phi",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    voidfractionf*fvc::flux(U)
);


label pRefCell = 0;
scalar pRefValue = 0.0;
setRefCell(p, mesh.solutionDict().subDict("PISO"), pRefCell, pRefValue);
mesh.setFluxRequired(p.name());


// * * * * * * * * * * * * * * * Socket coupler * * * * * * * * * * * * * * //

triboGasCoupler coupler;
if (useCoupler)
{
    coupler.connect
    (
        couplingProperties, mesh, runTime, rho.value(), nu.value(), modelType
    );
}
