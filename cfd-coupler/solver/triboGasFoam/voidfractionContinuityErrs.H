// Continuity errors of  [d(eps)/dt] + div(phi) = 0

{
    volScalarField contErr(fvc::div(phi));

    if (ddtVoidfraction)
    {
        contErr += fvc::ddt(voidfraction);
    }

    const scalar sumLocalContErr = runTime.deltaTValue()*
        mag(contErr)().weightedAverage(mesh.V()).value();

    const scalar globalContErr = runTime.deltaTValue()*
        contErr.weightedAverage(mesh.V()).value();

    cumulativeContErr += globalContErr;

    Info<< "time step continuity errors : sum local = " << sumLocalContErr
        << ", global = " << globalContErr
        << ", cumulative = " << cumulativeContErr
        << endl;
}
